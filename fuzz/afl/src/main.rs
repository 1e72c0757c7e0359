//! `psi-afl <target>`: one AFL++ persistent-mode harness for every fuzz
//! target, running the same check as the libFuzzer target of that name.
//! afl.rs installs a panic hook that aborts, so a broken contract is an AFL
//! crash; `checks::init` wraps it to let through the third-party panics our
//! readers contain, exactly as under libFuzzer.

#[allow(dead_code, clippy::all)]
#[path = "../../src/checks.rs"]
mod checks;

fn main() {
    let name = std::env::args().nth(1).unwrap_or_default();
    let Some(&(_, check)) = checks::TARGETS.iter().find(|(n, _)| *n == name) else {
        let names: Vec<&str> = checks::TARGETS.iter().map(|(n, _)| *n).collect();
        eprintln!("usage: psi-afl <{}>", names.join("|"));
        std::process::exit(2);
    };
    afl::fuzz!(|data: &[u8]| {
        checks::init();
        check(data);
    });
}
