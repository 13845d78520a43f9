//! Replays every saved input under `regressions/<target>/` through its harness
//! (stable toolchain: `cd fuzz && cargo test`). A panic or a failed assertion
//! in a harness fails this test, so a fixed crash stays fixed.

use std::path::Path;

#[test]
fn replay_regressions() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    let mut count = 0;
    for (name, harness) in fsvs_fuzz::harness::ALL {
        let dir = root.join(name);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        files.sort();
        for file in files {
            let data = std::fs::read(&file).unwrap_or_default();
            eprintln!("replaying {}", file.display());
            harness(&data);
            count += 1;
        }
    }
    eprintln!("{count} regression inputs replayed");
}

#[test]
fn harnesses_accept_trivial_inputs() {
    for (_, harness) in fsvs_fuzz::harness::ALL {
        harness(&[]);
        harness(&[0xff; 64]);
        harness(&(0..=255u8).collect::<Vec<_>>());
    }
}
