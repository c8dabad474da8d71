//! Prints every built-in scenario's TOML into the folder given as the first argument.
fn main() {
    let dir = std::env::args().nth(1).unwrap_or_else(|| ".".into());
    for n in scenario::BUILTIN_NAMES {
        let sc = scenario::Scenario::builtin(n).unwrap();
        std::fs::write(format!("{dir}/show-{n}.toml"), sc.to_toml()).unwrap();
    }
}
