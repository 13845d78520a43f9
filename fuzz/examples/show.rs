//! Replays one fuzz input and prints what the harness decoded (reproducers):
//! `FSVS_FUZZ_SHOW=1 cargo run --example show -- TARGET FILE`.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(target), Some(file)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: show TARGET FILE");
        std::process::exit(2);
    };
    let data = std::fs::read(file).unwrap_or_default();
    for (name, harness) in fsvs_fuzz::harness::ALL {
        if name == target {
            harness(&data);
            println!("no failure");
            return;
        }
    }
    eprintln!("unknown target {target}");
    std::process::exit(2);
}
