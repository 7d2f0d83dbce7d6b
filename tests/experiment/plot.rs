//! The figures as a reader meets them: integer axes labelled with whole
//! numbers, sizes that double on a log scale with a tick at each size, the
//! legend beside the data, and lines told apart by marker shape and dash.

use relplan_experiment::plot::{doubling, lines, Panel, Series, XAxis};

/// Every text of an SVG with its x position.
fn texts(svg: &str) -> Vec<(f64, String)> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|t| {
            let x: f64 = t.split("x=\"").nth(1)?.split('"').next()?.parse().ok()?;
            let body = t.split('>').nth(1)?.split('<').next()?.trim().to_string();
            Some((x, body))
        })
        .collect()
}

fn svg(name: &str, x: XAxis, panels: &[Panel]) -> String {
    let p = std::env::temp_dir().join(format!("relplan-plot-{name}-{}.svg", std::process::id()));
    lines(&p, "a plot", x, panels).unwrap();
    let s = std::fs::read_to_string(&p).unwrap();
    let _ = std::fs::remove_file(&p);
    s
}

#[test]
fn integer_axes_show_whole_numbers_and_doubling_sizes_a_log_scale() {
    let a = Series {
        label: "first".into(),
        points: (1..=5).map(|e| (e as f64, e as f64, 0.1)).collect(),
    };
    let s = svg(
        "int",
        XAxis {
            desc: "episode",
            integer: true,
            log: false,
        },
        &[Panel {
            y_desc: "count",
            series: std::slice::from_ref(&a),
        }],
    );
    let labels: Vec<String> = texts(&s)
        .into_iter()
        .map(|t| t.1)
        .filter(|t| t.parse::<f64>().is_ok())
        .collect();
    // The x labels (after the y axis's) are 1..5, once each.
    let tail: Vec<&str> = labels
        .iter()
        .rev()
        .take(5)
        .rev()
        .map(String::as_str)
        .collect();
    assert_eq!(tail, ["1", "2", "3", "4", "5"], "{labels:?}");
    // Sizes that double: one tick per size, equally spaced.
    let sizes = [25.0, 50.0, 100.0, 200.0, 400.0];
    assert!(doubling(&sizes) && !doubling(&[1.0, 2.0, 3.0, 4.0]));
    let b = Series {
        label: "curve".into(),
        points: sizes.iter().map(|&n| (n, 1.0 / n, 0.0)).collect(),
    };
    let s = svg(
        "log",
        XAxis {
            desc: "experiences",
            integer: true,
            log: true,
        },
        &[Panel {
            y_desc: "distance",
            series: std::slice::from_ref(&b),
        }],
    );
    let ticks: Vec<(f64, String)> = texts(&s)
        .into_iter()
        .filter(|(_, t)| ["25", "50", "100", "200", "400"].contains(&t.as_str()))
        .collect();
    assert_eq!(ticks.len(), 5, "{ticks:?}");
    let gaps: Vec<f64> = ticks.windows(2).map(|w| w[1].0 - w[0].0).collect();
    assert!(gaps.iter().all(|g| (g - gaps[0]).abs() <= 1.0), "{gaps:?}");
}

#[test]
fn the_legend_is_beside_the_data_and_lines_differ_in_shape() {
    let series: Vec<Series> = (0..4)
        .map(|i| Series {
            label: format!("line {i}"),
            points: (0..6)
                .map(|x| (x as f64, (x * (i + 1)) as f64, 0.5))
                .collect(),
        })
        .collect();
    let s = svg(
        "legend",
        XAxis {
            desc: "x",
            integer: true,
            log: false,
        },
        &[Panel {
            y_desc: "y",
            series: &series,
        }],
    );
    // The plots take the left 860 pixels; every label is to their right.
    for (x, t) in texts(&s)
        .into_iter()
        .filter(|(_, t)| t.starts_with("line "))
    {
        assert!(x > 860.0, "{t} at {x}");
    }
    // Circles, triangles (polygons), squares (rects) and crosses (lines):
    // the first two shapes are each drawn at every point and in the legend.
    assert_eq!(s.matches("<circle").count(), 6 + 1);
    assert_eq!(s.matches("<polygon").count(), 6 + 1);
}
