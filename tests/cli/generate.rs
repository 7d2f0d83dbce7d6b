//! `relplan generate`: checked instances of any size, and usage errors.

use crate::common::root;
use relplan_task::load::load;

#[test]
fn generate_writes_checked_instances_of_any_size() {
    let exe = env!("CARGO_BIN_EXE_relplan");
    let dir = std::env::temp_dir().join(format!("relplan-gen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("instance12.rddl");
    let o = std::process::Command::new(exe)
        .args(["generate", "triangle-tireworld", "--size", "12", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::copy(
        root().join("domains/triangle-tireworld/domain.rddl"),
        dir.join("domain.rddl"),
    )
    .unwrap();
    let t = load(&[dir.clone()], None).unwrap();
    // m = 25 locations along a side: 325 in all.
    assert_eq!(
        t.state
            .iter()
            .filter(|f| f.name.starts_with("vehicle-at("))
            .count(),
        325
    );
    let _ = std::fs::remove_dir_all(&dir);
    // Bad requests get a message and the usage status.
    for args in [
        vec!["generate", "sokoban"],
        vec!["generate", "triangle-tireworld", "--size", "0"],
        vec!["generate", "cranfield", "--variant", "exp9"],
        vec!["generate", "elevators", "--to", "ppddl"],
    ] {
        let o = std::process::Command::new(exe)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(3), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("error:"),
            "{args:?}"
        );
    }
    // The same seed gives the same layout, another seed another one.
    let gen = |seed: &str| {
        std::process::Command::new(exe)
            .args([
                "generate",
                "exploding-blocksworld",
                "--size",
                "8",
                "--seed",
                seed,
            ])
            .output()
            .unwrap()
            .stdout
    };
    assert_eq!(gen("5"), gen("5"));
    assert_ne!(gen("5"), gen("6"));
}
