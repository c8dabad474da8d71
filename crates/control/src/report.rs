//! What a control run reports, written once for the CLI, the Python bindings and library users:
//! the `[activation]` block of a scenario's TOML and a run's (mu, eps) at target times.

use scenario::{ModelRun, Scenario};

/// The activation block of a scenario TOML (`[activation]` to the next section), as
/// `scenario show` prints it.
pub fn activation_block(sc: &Scenario) -> String {
    let text = sc.to_toml();
    let mut out = String::new();
    let mut inside = false;
    for line in text.lines() {
        if line.starts_with('[') {
            inside = line == "[activation]";
        }
        if inside {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// mu, eps of a run linearly interpolated at the target times (the last sample held after
/// the run's end; NaN for a run without samples).
pub fn at_times(run: &ModelRun, t: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = &run.samples;
    if s.is_empty() {
        return (vec![f64::NAN; t.len()], vec![f64::NAN; t.len()]);
    }
    let mut mu = Vec::with_capacity(t.len());
    let mut eps = Vec::with_capacity(t.len());
    for &x in t {
        let i = s.partition_point(|p| p.t < x);
        let (m, e) = if i == 0 {
            (s[0].mu, s[0].eps)
        } else if i >= s.len() {
            (s[s.len() - 1].mu, s[s.len() - 1].eps)
        } else {
            let (a, b) = (&s[i - 1], &s[i]);
            let w = (x - a.t) / (b.t - a.t);
            (a.mu + w * (b.mu - a.mu), a.eps + w * (b.eps - a.eps))
        };
        mu.push(m);
        eps.push(e);
    }
    (mu, eps)
}
