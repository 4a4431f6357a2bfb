//! The text and JSON summaries of a run.

use anyhow::Result;
use s40_engine::{ChipReport, Finished, SinkLog};
use s40_mapping::{Relay, RoleInfo};
use std::fmt::Write as _;

pub use s40_reports::group;

/// A duration in seconds with a fitting unit.
pub fn seconds(s: f64) -> String {
    match s {
        s if s >= 1.0 => format!("{s:.3} s"),
        s if s >= 1e-3 => format!("{:.3} ms", s * 1e3),
        s if s >= 1e-6 => format!("{:.3} µs", s * 1e6),
        s => format!("{:.1} ns", s * 1e9),
    }
}

/// An energy in joules with a fitting unit.
pub fn joules(j: f64) -> String {
    match j {
        j if j >= 1e-3 => format!("{:.3} mJ", j * 1e3),
        j if j >= 1e-6 => format!("{:.3} µJ", j * 1e6),
        j => format!("{:.3} nJ", j * 1e9),
    }
}

/// The text summary: `sinks` are what the sinks got (whether or not the run
/// finished), `fin` what only a finished run knows.
pub fn text(name: &str, status: &str, r: &ChipReport, (roles, relays): (&[RoleInfo], &[Relay]), sinks: &[SinkLog], fin: Option<&Finished>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "run      {name}");
    let _ = writeln!(s, "profile  {} (step {:.1} ns)", r.profile, r.step_ps as f64 / 1000.0);
    let _ = writeln!(s, "status   {status} at step {} ({})", group(r.steps), seconds(r.seconds));
    let _ = writeln!(s, "power    {:.3} mW average, {:.2}% of max; energy {}", r.power_mw, r.power_pct_of_max, joules(r.energy_j));
    let _ = writeln!(s, "work     {} opcodes, {} words moved", group(r.ops), group(r.transfers));
    let _ = writeln!(s, "events   fingerprint {}", r.fingerprint);
    let _ = writeln!(s);
    let _ = writeln!(s, "core  pos     role                 program                          words  opcodes      active   energy");
    for RoleInfo { core: id, role, program, words: size } in roles {
        let c = &r.cores[id.0 as usize];
        let _ = writeln!(
            s,
            "{:<5} {:<7} {:<20} {:<32} {:>5}  {:>11}  {:>6.2}%  {}",
            id.0,
            format!("({},{})", c.x, c.y),
            role,
            program,
            size,
            group(c.ops),
            c.activity * 100.0,
            joules(c.energy_j)
        );
    }
    let idle = r.cores.len() - roles.len();
    if idle > 0 {
        let _ = writeln!(s, "({idle} cores without a program, waiting for code)");
    }
    if !relays.is_empty() {
        let words: u64 = relays.iter().map(|rl| r.cores[rl.core.0 as usize].words_by_port.values().map(|w| w.words_in).sum::<u64>()).sum();
        let energy: f64 = relays.iter().map(|rl| r.cores[rl.core.0 as usize].energy_j).sum();
        let _ = writeln!(
            s,
            "relay tax: {} relay cores forwarded {} words for {} ({:.2}% of the chip's energy)",
            relays.len(),
            group(words),
            joules(energy),
            if r.energy_j > 0.0 { energy / r.energy_j * 100.0 } else { 0.0 }
        );
    }
    for sink in sinks {
        let _ = writeln!(s, "\n{}", sink_line(sink, r));
    }
    if let Some(f) = fin {
        for (name, left) in &f.undelivered {
            let _ = writeln!(s, "source `{name}`: {left} words never read");
        }
    }
    s
}

fn sink_line(sink: &SinkLog, r: &ChipReport) -> String {
    let words: Vec<String> = sink.words.iter().map(|(_, w)| w.get().to_string()).collect();
    let shown = if words.len() > 12 {
        format!("{} … {}", words[..8].join(" "), words[words.len() - 3..].join(" "))
    } else {
        words.join(" ")
    };
    let last = sink.words.last().map(|(t, _)| t.0.div_ceil(r.step_ps)).unwrap_or(0);
    format!("sink `{}`: {} words, last at step {}: {shown}", sink.name, group(sink.words.len() as u64), group(last))
}

/// The JSON report: status, chip counters and sink words.
pub fn json(name: &str, status: &str, r: &ChipReport, sinks: &[SinkLog]) -> Result<String> {
    let sinks: Vec<serde_json::Value> = sinks
        .iter()
        .map(|s| {
            serde_json::json!({
                "name": s.name,
                "words": s.words.iter().map(|(_, w)| w.get()).collect::<Vec<_>>(),
                "times-ps": s.words.iter().map(|(t, _)| t.0).collect::<Vec<_>>(),
            })
        })
        .collect();
    let v = serde_json::json!({ "run": name, "status": status, "report": r, "sinks": sinks });
    Ok(serde_json::to_string_pretty(&v)? + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grouping_and_units() {
        assert_eq!(group(24988679), "24,988,679");
        assert_eq!(group(999), "999");
        assert_eq!(seconds(0.04), "40.000 ms");
        assert_eq!(joules(3e-9), "3.000 nJ");
    }
}
