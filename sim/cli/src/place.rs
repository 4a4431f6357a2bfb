//! `s40 place`: search placements for a scenario or placement, simulate the
//! best candidates in full, write them and their table. The search is
//! `s40_scenarios::place`; this module parses options, prints, writes.

use crate::commands::{interrupt_flag, out, write_file, Failure};
use anyhow::{bail, Result};
use s40_mapping::place::Anneal;
use s40_reports::write::ReportDir;
use s40_scenarios::place::{Candidate, Objective, Options, Outcome, Search};
use s40_scenarios::sweep::{write_tables, Meta};
use crate::args::PlaceArgs;
use std::path::Path;

fn group(n: u64) -> String {
    let s = n.to_string();
    let mut o = String::new();
    for (i, ch) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            o.push(',');
        }
        o.push(ch);
    }
    o
}

/// `s40 place BASE`.
pub fn place(o: &PlaceArgs) -> Result<()> {
    let objective: Objective = o.objective.parse().map_err(|e: String| anyhow::anyhow!("--objective {e}"))?;
    for (flag, n) in [("--candidates", o.candidates as u64), ("--restarts", o.restarts as u64), ("--moves", o.moves), ("--probe-steps", o.probe_steps)] {
        if n == 0 {
            bail!("{flag} 0: give at least 1");
        }
    }
    if o.jobs == Some(0) {
        bail!("-j 0: the search runs on at least one thread");
    }
    let jobs = o.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from)).max(1);
    let search = Search::load(&o.base, o.placement.as_deref(), &o.free, o.data.as_deref())?;
    let p = &search.problem;
    let free = p.free().count();
    out(&format!(
        "place     {} (placement {}): {} roles, {free} free, {} pinned, {} links; objective {}, seed {}\n",
        o.base.display(),
        search.placement_file.display(),
        p.roles.len(),
        p.roles.len() - free,
        p.links.len(),
        o.objective,
        o.seed
    ))?;
    let opts = Options { objective, anneal: Anneal { seed: o.seed, restarts: o.restarts, moves: o.moves }, candidates: o.candidates, probe_steps: o.probe_steps, jobs };
    let flag = interrupt_flag();
    let outcome = search.run(&opts, Some(&flag))?;
    if flag.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Failure::Interrupted(format!("interrupted while the candidates ran; nothing written to {}", o.out.display())).into());
    }
    let dir = ReportDir::claim(&o.out).map_err(Failure::Output)?;
    let text = summary(o, &opts, &outcome);
    for c in &outcome.candidates {
        write_file(&dir, &format!("candidate-{}.json", c.label), search.placement_text(c, dir.path()).as_bytes())?;
    }
    let best = outcome.candidates.iter().find(|c| c.label != "given");
    if let Some(b) = best {
        write_file(&dir, "best.json", search.placement_text(b, dir.path()).as_bytes())?;
    }
    let rows: Vec<_> = outcome.candidates.iter().map(|c| c.row.clone()).collect();
    let meta = Meta { sweep: o.base.display().to_string(), hash: search_hash(o), axes: vec!["candidate".into()], runs: rows.iter().map(|r| r.id.clone()).collect(), shard: [0, 1] };
    let title = format!("placements of {}", search.placement_file.display());
    for (name, bytes) in write_tables(&title, "candidates", &meta, &rows).map_err(|e| anyhow::anyhow!("candidate tables: {e}"))? {
        write_file(&dir, &name, &bytes)?;
    }
    write_file(&dir, "place.md", text.as_bytes())?;
    out(&text)?;
    out(&format!("results in {}: best.json, candidate-*.json, candidates.csv/.jsonl/.md, pareto.png, place.md\n", o.out.display()))?;
    match best {
        Some(b) if b.row.status == "ok" => Ok(()),
        _ => Err(Failure::RunsFailed("no candidate ran to a correct end; candidates.md says why".into()).into()),
    }
}

/// A hash of the options that decide the result: the candidates table's id.
fn search_hash(o: &PlaceArgs) -> String {
    let text = format!("{:?}|{:?}|{:?}|{}|{}|{}|{}|{}|{}", o.base, o.placement, o.free, o.objective, o.seed, o.candidates, o.restarts, o.moves, o.probe_steps);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{:012x}", h >> 16)
}

fn cell(c: &Candidate) -> [String; 9] {
    let m = c.row.metrics.as_ref();
    let num = |k: &str| c.row.extra.get(k).map(|v| v.to_string()).unwrap_or_else(|| "-".into());
    [
        c.label.clone(),
        c.row.id.clone(),
        c.row.status.clone(),
        c.row.extra.get("proxy").and_then(|v| v.as_f64()).map(|v| format!("{v:.2}")).unwrap_or_default(),
        m.map(|m| m.relays.to_string()).unwrap_or_default(),
        m.map(|m| group(m.steps)).unwrap_or_default(),
        m.map(|m| format!("{:.3}", m.mj_per_frame)).unwrap_or_default(),
        num("bit_exact"),
        format!("{:.2}", c.row.wall_s),
    ]
}

/// What the command prints, and `place.md`.
fn summary(o: &PlaceArgs, opts: &Options, r: &Outcome) -> String {
    let [search_s, probe_s, runs_s] = r.seconds;
    let mut s = format!(
        "search    {} restarts x {} moves, twice (every link alike, then weighted by the probe's words): {search_s:.2} s; \
         {} distinct end states, {} legal\n",
        opts.anneal.restarts,
        group(opts.anneal.moves),
        r.found,
        r.found - r.illegal
    );
    let (lo, hi) = r.probe.words.iter().fold((u64::MAX, 0), |(a, b), (_, w)| (a.min(*w), b.max(*w)));
    s += &format!(
        "probe     a first legal placement for {} steps (limit {}): {} to {} words a link, {probe_s:.2} s\n",
        group(r.probe.steps),
        group(opts.probe_steps),
        group(if lo == u64::MAX { 0 } else { lo }),
        group(hi)
    );
    s += &format!("runs      {} in full on {}: {runs_s:.2} s\n\n", crate::commands::plural(r.candidates.len(), "candidate"), crate::commands::plural(opts.jobs, "thread"));
    let head = ["candidate", "id", "status", "proxy", "relays", "steps", "mJ", "bit-exact", "wall s"];
    s += &format!("| {} |\n|{}\n", head.join(" | "), " --- |".repeat(head.len()));
    for c in &r.candidates {
        s += &format!("| {} |\n", cell(c).join(" | "));
    }
    for c in r.candidates.iter().filter(|c| c.row.status != "ok") {
        s += &format!("\ncandidate {}: {} {}", c.label, c.row.status, c.row.error.as_deref().unwrap_or(""));
    }
    let best = r.candidates.iter().find(|c| c.label != "given");
    if let Some(b) = best {
        let steps = |c: &Candidate| c.row.metrics.as_ref().map(|m| m.steps);
        s += &format!("\nbest      candidate {} -> {}\n", b.label, Path::new(&o.out).join("best.json").display());
        if let (Some(g), Some(bs)) = (r.candidates.iter().find(|c| c.label == "given"), steps(b)) {
            if let Some(gs) = steps(g).filter(|_| g.row.status == "ok") {
                let rel = (bs as f64 - gs as f64) / gs as f64 * 100.0;
                let relays = |c: &Candidate| c.row.metrics.as_ref().map_or(0, |m| m.relays);
                s += &format!("          {rel:+.2}% steps against the given placement ({} relays there, {} here)\n", relays(g), relays(b));
            }
        }
        s += &format!("\n{}", b.map);
    }
    s
}
