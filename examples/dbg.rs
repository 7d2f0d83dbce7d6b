use relplan::ground;
use relplan::lint::check_files;
use relplan::model::CheckOptions;
fn main() {
    let files: Vec<std::path::PathBuf> = std::env::args().skip(1).map(Into::into).collect();
    let r = check_files(&files, &CheckOptions::default()).unwrap();
    let t = ground::ground(&r.model, 0).unwrap();
    let sim = relplan::sim::Simulator::new(&t);
    let p = sim.table_parents();
    println!(
        "{} tables, {} parents in all: {:?}",
        p.len(),
        p.iter().sum::<usize>(),
        p
    );
    println!(
        "bernoulli next: {}",
        t.next_cpfs.iter().filter(|c| c.is_random()).count()
    );
}
