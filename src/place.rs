//! `s40 place`: search placements for a scenario or placement, simulate the
//! best candidates in full, write them and their table. The search is
//! `s40_scenarios::place`; this module parses options, prints, writes.

use crate::commands::{interrupt_flag, out, write_file, Failure};
use anyhow::{bail, Result};
use s40_mapping::place::Anneal;
use s40_reports::write::ReportDir;
use s40_scenarios::place::{Candidate, Objective, Options, Outcome, Search};
use s40_scenarios::sweep::{write_tables, Charts, Meta, MetaRun};
use crate::args::PlaceArgs;
use std::path::Path;

/// Most restarts a search takes.
const MAX_RESTARTS: usize = 100_000;
/// Most moves a search takes over all its restarts.
const MAX_MOVES: u128 = 100_000_000_000;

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
    // The annealing keeps one result a restart and runs every move: sized
    // here, so a search that would take years or more memory than there is
    // is refused before it starts.
    if o.restarts > MAX_RESTARTS {
        bail!("--restarts {}: at most {} (each keeps its result until the end); more restarts rarely find more: raise --moves instead", o.restarts, s40_reports::group(MAX_RESTARTS as u64));
    }
    let total = (o.restarts as u128) * u128::from(o.moves);
    if total > MAX_MOVES {
        bail!(
            "--restarts {} x --moves {} is {:.1e} moves, past the {:.0e} that take nearly 2 hours on a core (16 million moves a second): lower one of them",
            o.restarts,
            o.moves,
            total as f64,
            MAX_MOVES as f64
        );
    }
    let jobs = o.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from)).max(1);
    // The folder first, so an unusable --out is refused before the search.
    let dir = ReportDir::claim(&o.out).map_err(Failure::Output)?;
    let search = Search::load(&o.base, o.placement.as_deref(), &o.free, o.data.as_deref())?;
    let p = &search.problem;
    let free = p.free().count();
    let text = std::sync::Mutex::new(String::new());
    let say = |line: String| {
        text.lock().unwrap_or_else(|e| e.into_inner()).push_str(&line);
        // Progress lines: a closed stdout fails the final print, not the search.
        let _ = out(&line);
    };
    say(format!(
        "place     {} (placement {}): {} roles, {free} free, {} pinned, {} links; objective {}, seed {}\n",
        o.base.display(),
        search.placement_file.display(),
        p.roles.len(),
        p.roles.len() - free,
        p.links.len(),
        o.objective,
        o.seed
    ));
    let opts = Options { objective, anneal: Anneal { seed: o.seed, restarts: o.restarts, moves: o.moves }, candidates: o.candidates, probe_steps: o.probe_steps, jobs };
    let flag = interrupt_flag();
    let Some(outcome) = search.run(&opts, Some(&flag), &say)? else {
        return Err(Failure::Interrupted(format!("interrupted; nothing written to {}", o.out.display())).into());
    };
    let mut text = text.into_inner().unwrap_or_else(|e| e.into_inner());
    let table = summary(o, objective, &outcome);
    // Candidate files of an earlier search in this folder would not match the table.
    if let Ok(entries) = std::fs::read_dir(dir.path()) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with("candidate-") && name.ends_with(".json") {
                std::fs::remove_file(e.path()).map_err(|err| Failure::Output(std::io::Error::new(err.kind(), format!("{}: {err}", e.path().display()))))?;
            }
        }
    }
    for c in &outcome.candidates {
        write_file(&dir, &format!("candidate-{}.json", c.label), search.placement_text(c, dir.path()).as_bytes())?;
    }
    let best = outcome.candidates.iter().find(|c| c.label != "given");
    if let Some(b) = best {
        write_file(&dir, "best.json", search.placement_text(b, dir.path()).as_bytes())?;
    }
    let rows: Vec<_> = outcome.candidates.iter().map(|c| c.row.clone()).collect();
    let here = std::path::absolute(".").unwrap_or_default();
    let meta = Meta {
        sweep: o.base.display().to_string(),
        hash: search_hash(o),
        axes: vec!["candidate".into()],
        runs: rows.iter().map(|r| MetaRun { id: r.id.clone(), settings: r.settings.clone() }).collect(),
        shard: [0, 1],
        sweep_dir: here.clone(),
        base_dir: here,
    };
    let title = format!("placements of {}", search.placement_file.display());
    for (name, bytes) in write_tables(&title, "candidates", &meta, &rows, dir.path(), Charts::default()).map_err(|e| anyhow::anyhow!("candidate tables: {e}"))? {
        write_file(&dir, &name, &bytes)?;
    }
    let files = format!(
        "results in {}: best.json, candidate-*.json, candidates.csv/.jsonl/.md, pareto.png/.svg, axis-candidate.png/.svg, place.md\n",
        o.out.display()
    );
    text += &table;
    text += &files;
    write_file(&dir, "place.md", text.as_bytes())?;
    out(&(table + &files))?;
    match best {
        Some(b) if b.row.status == "ok" => Ok(()),
        _ => Err(Failure::RunsFailed("no candidate ran to a correct end; candidates.md says why".into()).into()),
    }
}

/// A hash of the options that decide the result: the candidates table's id.
fn search_hash(o: &PlaceArgs) -> String {
    s40_scenarios::sweep::hash(&format!("{:?}|{:?}|{:?}|{}|{}|{}|{}|{}|{}", o.base, o.placement, o.free, o.objective, o.seed, o.candidates, o.restarts, o.moves, o.probe_steps))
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
        m.map(|m| s40_reports::group(m.steps)).unwrap_or_default(),
        m.map(|m| s40_reports::four_digits(m.mj_per_frame, 12)).unwrap_or_default(),
        num("bit_exact"),
        format!("{:.2}", c.row.wall_s),
    ]
}

/// The table of candidates and the best one, after the phase lines.
fn summary(o: &PlaceArgs, objective: Objective, r: &Outcome) -> String {
    let head = ["candidate", "id", "status", "proxy", "relays", "steps", "mJ", "bit-exact", "wall s"];
    let mut s = format!("\n| {} |\n|{}\n", head.join(" | "), " --- |".repeat(head.len()));
    for c in &r.candidates {
        s += &format!("| {} |\n", cell(c).join(" | "));
    }
    for c in r.candidates.iter().filter(|c| c.row.status != "ok") {
        let what = if c.label == "given" { "the given placement".to_string() } else { format!("candidate {}", c.label) };
        let how = if c.row.status == "error" { "refused" } else { c.row.status.as_str() };
        s += &format!("\n{what}: {how}: {}\n", c.row.error.as_deref().unwrap_or(""));
    }
    let Some(b) = r.candidates.iter().find(|c| c.label != "given") else { return s };
    s += &format!("\nbest      candidate {} by {} -> {}\n", b.label, o.objective, Path::new(&o.out).join("best.json").display());
    let given = r.candidates.iter().find(|c| c.label == "given" && c.row.status == "ok");
    if let (Some(g), Some(bm)) = (given, b.row.metrics.as_ref()) {
        if let Some(gm) = g.row.metrics.as_ref() {
            let pct = |a: f64, b: f64| if b == 0.0 { 0.0 } else { (a - b) / b * 100.0 };
            let steps = format!("{:+.2}% steps", pct(bm.steps as f64, gm.steps as f64));
            let energy = format!("{:+.2}% energy", pct(bm.mj_per_frame, gm.mj_per_frame));
            let relays = format!("{} relay(s) against {}", bm.relays, gm.relays);
            let said = match objective {
                Objective::Energy => [energy, steps, relays],
                Objective::Relays => [relays, steps, energy],
                _ => [steps, energy, relays],
            };
            s += &format!("          against the given placement: {}\n", said.join(", "));
        }
    }
    s += &format!("\n{}", b.map);
    s
}
