use relplan::plan::{Config, Thts, ValueIteration};
use relplan::sim::policy::Policy;
use relplan::sim::{rng, Simulator};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let files: Vec<std::path::PathBuf> = vec![args[1].clone().into()];
    let task = relplan::load::load(&files, None)
        .map_err(|e| e.message)
        .unwrap();
    let vi = ValueIteration::solve(&task, &Default::default()).ok();
    if let Some(vi) = &vi {
        println!("vi init value {}", vi.initial_value(40));
    }
    for iters in [100u64, 1000, 10000, 100000, 1000000] {
        let mc = std::env::var("MC").is_ok();
        let cfg = Config {
            time_per_decision: None,
            iterations: Some(iters),
            backup: if mc {
                relplan::plan::Backup::MonteCarlo
            } else {
                relplan::plan::Backup::PartialBellman
            },
            ..Config::default()
        };
        let mut t = Thts::new(&task, cfg).unwrap();
        let mut sim = Simulator::new(&task);
        let mut out = task.noop();
        t.act(
            &mut sim,
            &task.init,
            task.horizon.unwrap(),
            &mut rng(1),
            &mut out,
        );
        println!(
            "iters {iters}: root {:.3} solved {} stopped {} trials {} nodes {}",
            t.last.root_value,
            t.last.root_solved,
            t.last.stopped_by,
            t.last.trials,
            t.last.decision_nodes
        );
        for (set, v, q) in t.root_children() {
            println!(
                "   {:?} visits {v} q {q:.3}",
                set.iter()
                    .map(|&i| task.actions[i as usize].name.clone())
                    .collect::<Vec<_>>()
            );
        }
    }
}
