//! `summary.md` and `summary.json`: the run's figures beside the paper's,
//! then a row per programmed core and per role group.

use crate::FigureRow;
use s40_engine::ChipReport;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One programmed core for the tables: id, role, program.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct CoreRole {
    /// Core id (on a board, the board's).
    pub core: u16,
    /// What tables call the core: its id, or `chip:core` on a board.
    pub name: String,
    /// Role name.
    pub role: String,
    /// Program file.
    pub program: String,
}

/// The role group a role belongs to: its name without trailing digits,
/// without a relay suffix, and without the `chip/` prefix of a copy of a
/// placement on a board's chips, so the copies group together (`pe12` →
/// `pe`, `relay:a.out#2` → `relay`, `b/pe3` → `pe`).
pub fn group_of(role: &str) -> String {
    if role.starts_with("relay:") {
        return "relay".into();
    }
    let role = role.split_once('/').map_or(role, |(_, r)| r);
    role.trim_end_matches(|c: char| c.is_ascii_digit()).to_string()
}

/// Per role group: (cores, opcodes, summed activity, energy in J), from
/// (core, role) pairs.
pub fn role_groups<'a>(r: &ChipReport, roles: impl Iterator<Item = (u16, &'a str)>) -> BTreeMap<String, (usize, u64, f64, f64)> {
    let mut groups: BTreeMap<String, (usize, u64, f64, f64)> = BTreeMap::new();
    for (core, role) in roles {
        let c = &r.cores[core as usize];
        let g = groups.entry(group_of(role)).or_default();
        g.0 += 1;
        g.1 += c.ops;
        g.2 += c.activity;
        g.3 += c.energy_j;
    }
    groups
}

/// The Markdown summary; `facts` are the summary's labelled lines (what
/// ran, how exact it was), listed under the head when there are any.
pub fn markdown(title: &str, facts: &[(String, String)], figures: &[FigureRow], r: &ChipReport, roles: &[CoreRole]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {title}\n");
    let _ = writeln!(s, "Profile `{}`, {} steps of {} ps, {:.3} mW average ({:.2}% of max), fingerprint `{}`.\n", r.profile, crate::group(r.steps), r.step_ps, r.power_mw, r.power_pct_of_max, r.fingerprint);
    for (label, text) in facts {
        let _ = match label.is_empty() {
            true => writeln!(s, "  `{text}`"),
            false => writeln!(s, "- **{label}**: {text}"),
        };
    }
    if !facts.is_empty() {
        let _ = writeln!(s);
    }
    if !figures.is_empty() {
        let _ = writeln!(s, "| figure | s40 | paper |\n| --- | ---: | ---: |");
        for f in figures {
            let _ = writeln!(s, "| {} | {} | {} |", f.name, f.ours, f.paper.as_deref().unwrap_or("-"));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Cores\n\n| core | (x,y) | role | program | opcodes | active % | suspended % | mW |\n| ---: | --- | --- | --- | ---: | ---: | ---: | ---: |");
    let secs = r.seconds.max(1e-18);
    for cr in roles {
        let c = &r.cores[cr.core as usize];
        let susp = if r.end_ps == 0 { 0.0 } else { c.suspended_ps as f64 / r.end_ps as f64 * 100.0 };
        let _ = writeln!(
            s,
            "| {} | ({},{}) | {} | {} | {} | {:.2} | {:.2} | {:.3} |",
            cr.name, c.x, c.y, cr.role, cr.program, c.ops, c.activity * 100.0, susp, c.energy_j / secs * 1e3
        );
    }
    let groups = role_groups(r, roles.iter().map(|cr| (cr.core, cr.role.as_str())));
    let _ = writeln!(s, "\n## Roles\n\n| role | cores | opcodes | mean active % | mW | share of energy % |\n| --- | ---: | ---: | ---: | ---: | ---: |");
    for (g, (n, ops, act, e)) in &groups {
        let _ = writeln!(
            s,
            "| {g} | {n} | {ops} | {:.2} | {:.3} | {:.2} |",
            act / *n as f64 * 100.0,
            e / secs * 1e3,
            if r.energy_j > 0.0 { e / r.energy_j * 100.0 } else { 0.0 }
        );
    }
    s
}
