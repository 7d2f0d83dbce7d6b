use relplan::ground;
use relplan::lint::check_files;
use relplan::model::CheckOptions;
fn main() {
    let files: Vec<std::path::PathBuf> = std::env::args().skip(1).map(Into::into).collect();
    let r = check_files(&files, &CheckOptions::default()).unwrap();
    let t0 = std::time::Instant::now();
    for _ in 0..50 {
        std::hint::black_box(ground::ground(&r.model, 0).unwrap());
    }
    println!("{:?} per grounding", t0.elapsed() / 50);
}
