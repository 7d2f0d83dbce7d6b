//! Mean, spread and standard error of a sample: the one helper every
//! report, bench and experiment summarises with.

/// A sample's size, mean, standard deviation (n − 1) and standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub se: f64,
}

impl Summary {
    /// The summary of `xs` (all zero for an empty sample; sd 0 for one value).
    pub fn of(xs: &[f64]) -> Summary {
        if xs.is_empty() {
            return Summary::default();
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = if xs.len() > 1 {
            xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let sd = var.sqrt();
        Summary {
            n: xs.len(),
            mean,
            sd,
            se: sd / n.sqrt(),
        }
    }
}

/// Mean, sample standard deviation and standard error, as a tuple.
pub fn summary(xs: &[f64]) -> (f64, f64, f64) {
    let s = Summary::of(xs);
    (s.mean, s.sd, s.se)
}
