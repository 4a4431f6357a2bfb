//! The summary a run prints: labelled lines (what ran, how it ended, how
//! exact it was), the figures beside the paper's, then tables; rendered as
//! text here, and as the same data in JSON through serde.
//!
//! Scenario kinds fill a [`Summary`] with their own lines; this module owns
//! how every summary looks, and the parts every run shares ([`run_lines`],
//! [`core_table`]).

use crate::{group, FigureRow};
use s40_engine::{ChipReport, SinkLog};
use std::fmt::Write as _;

/// A run's summary for people.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Labelled lines, `(label, text)`; an empty label continues the line above.
    pub lines: Vec<(String, String)>,
    /// The figures beside the paper's (may be empty).
    pub figures: Vec<FigureRow>,
    /// Text blocks after the figures (tables, notes), each ending in a newline.
    pub blocks: Vec<String>,
}

impl Summary {
    /// Add a labelled line.
    pub fn line(&mut self, label: &str, text: impl Into<String>) {
        self.lines.push((label.to_string(), text.into()));
    }

    /// The summary as text: labels in a column two wider than the longest,
    /// a blank line, the figures table, the blocks.
    pub fn text(&self) -> String {
        let w = self.lines.iter().map(|(l, _)| l.chars().count()).max().unwrap_or(0) + 2;
        let mut o = String::new();
        for (label, text) in &self.lines {
            let _ = writeln!(o, "{}", format!("{label:<w$}{text}").trim_end());
        }
        o.push('\n');
        if !self.figures.is_empty() {
            o += &figure_table(&self.figures);
        }
        for b in &self.blocks {
            o += b;
        }
        o
    }
}

/// The figures beside the paper's, one row a line under an `s40 paper` head.
pub fn figure_table(rows: &[FigureRow]) -> String {
    let mut o = format!("{:<28} {:>14} {:>14}\n", "", "s40", "paper");
    for row in rows {
        o += &format!("{:<28} {:>14} {:>14}\n", row.name, row.ours, row.paper.as_deref().unwrap_or("-"));
    }
    o
}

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

/// The lines every plain run starts with: file, profile, status, power, work, fingerprint.
pub fn run_lines(s: &mut Summary, name: &str, status: &str, r: &ChipReport) {
    s.line("run", name);
    s.line("profile", format!("{} (step {:.1} ns)", r.profile, r.step_ps as f64 / 1000.0));
    s.line("status", format!("{status} at step {} ({})", group(r.steps), seconds(r.seconds)));
    s.line("power", format!("{:.3} mW average, {:.2}% of max; energy {}", r.power_mw, r.power_pct_of_max, joules(r.energy_j)));
    s.line("work", format!("{} opcodes, {} words moved", group(r.ops), group(r.transfers)));
    s.line("events", format!("fingerprint {}", r.fingerprint));
}

/// One programmed core for the core table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TableRole {
    /// Core id.
    pub core: u16,
    /// Role name.
    pub role: String,
    /// Program file.
    pub program: String,
    /// RAM words the program uses.
    pub words: usize,
    /// True for a relay the mapper placed.
    pub relay: bool,
}

/// The per-core table, the relay tax, what the sinks got and what the
/// sources kept.
pub fn core_table(r: &ChipReport, roles: &[TableRole], sinks: &[SinkLog], undelivered: &[(String, usize)]) -> String {
    let mut s = String::new();
    let width = roles.iter().map(|t| t.program.chars().count()).max().unwrap_or(0).max(7);
    let _ = writeln!(s, "core  pos     role                 {:<width$} words  opcodes      active   energy", "program");
    for t in roles {
        let c = &r.cores[t.core as usize];
        let _ = writeln!(
            s,
            "{:<5} {:<7} {:<20} {:<width$} {:>5}  {:>11}  {:>6.2}%  {}",
            t.core,
            format!("({},{})", c.x, c.y),
            t.role,
            t.program,
            t.words,
            group(c.ops),
            c.activity * 100.0,
            joules(c.energy_j)
        );
    }
    let idle = r.cores.len() - roles.len();
    if idle > 0 {
        let _ = writeln!(s, "({idle} cores without a program, waiting for code)");
    }
    let relays: Vec<&TableRole> = roles.iter().filter(|t| t.relay).collect();
    if !relays.is_empty() {
        let words: u64 = relays.iter().map(|t| r.cores[t.core as usize].words_by_port.values().map(|w| w.words_in).sum::<u64>()).sum();
        let energy: f64 = relays.iter().map(|t| r.cores[t.core as usize].energy_j).sum();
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
    for (name, left) in undelivered {
        let _ = writeln!(s, "source `{name}`: {left} words never read");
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_line_up_and_units_fit() {
        let mut s = Summary::default();
        s.line("run", "a.json");
        s.line("profile", "s40c18");
        s.line("", "");
        assert_eq!(s.text(), "run      a.json\nprofile  s40c18\n\n\n");
        assert_eq!(seconds(0.04), "40.000 ms");
        assert_eq!(joules(3e-9), "3.000 nJ");
    }
}
