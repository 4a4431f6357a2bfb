//! `s40 sweep`: run a sweep file's runs (all, a shard, or as a Slurm job
//! array), append each row as it finishes, and write the tables and plots;
//! `s40 sweep merge` joins shard folders. The sweep itself (axes, runs,
//! rows, tables) is `s40_scenarios::sweep`.

use crate::commands::{interrupt_flag, out, write_file, Failure};
use anyhow::{bail, Context, Result};
use s40_reports::write::ReportDir;
use s40_scenarios::sweep::{label, read_rows, write_tables, Charts, Meta, MetaRun, Row, RunSpec, Sweep};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Options of `s40 sweep SPEC`.
#[derive(Debug)]
pub struct SweepOpts {
    /// The results folder.
    pub out: PathBuf,
    /// Runs at once.
    pub jobs: Option<usize>,
    /// Start over.
    pub fresh: bool,
    /// Keep each run's report folder.
    pub report_each: bool,
    /// `I/N`.
    pub shard: Option<String>,
    /// Slurm: submit, shards, partition, time, wait.
    pub slurm: Option<SlurmOpts>,
    /// List the runs only.
    pub dry_run: bool,
    /// Most runs the sweep may have.
    pub max_runs: usize,
    /// The figure the axis charts show.
    pub metric: Option<String>,
}

/// How to submit to Slurm.
#[derive(Debug)]
pub struct SlurmOpts {
    /// Array tasks.
    pub shards: usize,
    /// Partition.
    pub partition: Option<String>,
    /// Time limit a task.
    pub time: Option<String>,
    /// Wait and merge.
    pub wait: bool,
    /// CPUs a task.
    pub cpus_per_task: Option<u32>,
    /// Memory a task.
    pub mem: Option<String>,
    /// Account.
    pub account: Option<String>,
    /// Quality of service.
    pub qos: Option<String>,
    /// Other `#SBATCH` options.
    pub sbatch: Vec<String>,
}

fn parse_shard(text: &str) -> Result<[usize; 2]> {
    let bad = || anyhow::anyhow!("--shard {text}: expected I/N with 0 <= I < N, e.g. 0/4");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok([i, n])
}

/// The shard asked for: `--shard`, else Slurm's array task, else all.
fn shard(o: &SweepOpts) -> Result<[usize; 2]> {
    if let Some(s) = &o.shard {
        return parse_shard(s);
    }
    match (std::env::var("SLURM_ARRAY_TASK_ID"), std::env::var("SLURM_ARRAY_TASK_COUNT")) {
        (Ok(i), Ok(n)) => parse_shard(&format!("{i}/{n}")).context("from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT"),
        _ => Ok([0, 1]),
    }
}

fn load(spec: &Path, max_runs: usize) -> Result<Sweep> {
    let text = s40_mapping::files::read_text(spec).with_context(|| format!("cannot read {}", spec.display()))?;
    Ok(Sweep::load(spec, &text, max_runs)?)
}

/// Runs at once: `-j`, else the CPUs Slurm gave the task, else every core.
fn jobs(o: &SweepOpts) -> usize {
    let slurm = std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|v| v.trim().parse::<usize>().ok());
    o.jobs.or(slurm).unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from)).max(1)
}

/// `s40 sweep SPEC`.
pub fn sweep(spec: &Path, o: &SweepOpts) -> Result<()> {
    if o.jobs == Some(0) {
        bail!("-j 0: a sweep runs at least one run at a time");
    }
    if o.slurm.as_ref().is_some_and(|s| s.shards == 0) {
        bail!("--shards 0: a job array has at least one task");
    }
    let sw = load(spec, o.max_runs)?;
    if o.dry_run {
        let mut text = format!("sweep {} ({}): {}\n", sw.hash, sw.file, crate::commands::plural(sw.runs.len(), "run"));
        for r in &sw.runs {
            text += &format!("  {}  {}\n", r.id, s40_scenarios::sweep::label(&r.settings));
        }
        return out(&text);
    }
    if let Some(s) = &o.slurm {
        return submit(spec, &sw, o, s);
    }
    let [i, n] = shard(o)?;
    let meta = Meta::of(&sw, [i, n]);
    let dir = ReportDir::claim(&o.out).map_err(Failure::Output)?;
    let jsonl_path = o.out.join("sweep.jsonl");
    let meta_path = o.out.join("sweep.meta.json");
    let mut done: Vec<Row> = vec![];
    if !o.fresh {
        if let Ok(text) = std::fs::read_to_string(&meta_path) {
            let old: Meta = serde_json::from_str(&text).with_context(|| format!("{}: not a sweep's meta file of this version (--fresh starts the folder over)", meta_path.display()))?;
            // The same sweep file, grown or changed, reuses the rows whose
            // settings and inputs are unchanged; another file's rows, or
            // another shard's, are not this folder's to extend.
            if old.sweep != meta.sweep || old.shard != meta.shard {
                bail!(
                    "{} holds rows of another sweep or shard ({}, shard {}/{}); use --fresh to start over or choose another --out",
                    o.out.display(),
                    old.sweep,
                    old.shard[0],
                    old.shard[1]
                );
            }
            done = read_rows(&std::fs::read_to_string(&jsonl_path).unwrap_or_default(), &old).into_iter().filter(|r| r.status != "interrupted").collect();
        }
    }
    write_file(&dir, "sweep.meta.json", (serde_json::to_string_pretty(&meta)? + "\n").as_bytes())?;
    // A row is reused only while the files its run reads are unchanged.
    let shard_runs = sw.shard(i, n);
    done.retain(|d| shard_runs.iter().any(|r| r.id == d.id && d.inputs == sw.digest(r)));
    let todo: Vec<&RunSpec> = shard_runs.into_iter().filter(|r| !done.iter().any(|d| d.id == r.id)).collect();
    if o.report_each && !done.is_empty() {
        out(&format!("{} runs already in {} are not run again, so --report-each writes no report for them (--fresh runs them)\n", done.len(), o.out.display()))?;
    }
    // The rows kept, rewritten whole, then every new one appended as it ends.
    let kept: String = done.iter().map(|r| r.line(&meta, &o.out) + "\n").collect();
    write_file(&dir, "sweep.jsonl", kept.as_bytes())?;
    let jobs = jobs(o);
    let reused = done.len();
    let bar = progress(todo.len() as u64, done.len());
    let jsonl = Mutex::new(std::fs::OpenOptions::new().append(true).open(&jsonl_path).map_err(|e| Failure::Output(std::io::Error::new(e.kind(), format!("{}: {e}", jsonl_path.display()))))?);
    let write_error: Mutex<Option<std::io::Error>> = Mutex::new(None);
    let flag = interrupt_flag();
    let report_each = o.report_each.then(|| o.out.join("runs"));
    let on_row = |r: &Row| {
        if r.status != "interrupted" {
            let line = r.line(&meta, &o.out) + "\n";
            let mut f = jsonl.lock().unwrap_or_else(|e| e.into_inner());
            if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush()) {
                write_error.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(e);
            }
        }
        bar.inc(1);
        bar.set_message(format!("{} {}", r.id, r.status));
    };
    let keep = |r: &RunSpec, exp: &s40_scenarios::Experiment, m: &s40_scenarios::Measured| {
        if let Some(root) = &report_each {
            if let Err(e) = s40_scenarios::report::write_report_folder(&root.join(&r.id), exp, m).map_err(crate::commands::report_error) {
                write_error.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(std::io::Error::other(e.to_string()));
            }
        }
    };
    let keep: Option<&s40_scenarios::sweep::Keep<'_>> = if report_each.is_some() { Some(&keep) } else { None };
    let new = sw.execute(&todo, jobs, Some(&flag), &on_row, keep);
    bar.finish_and_clear();
    if let Some(e) = write_error.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(Failure::Output(e).into());
    }
    let interrupted = flag.load(std::sync::atomic::Ordering::Relaxed);
    let mut rows = done;
    let ran = new.iter().filter(|r| r.status != "interrupted").count();
    rows.extend(new.into_iter().filter(|r| r.status != "interrupted"));
    finish(&dir, &sw.file, &meta, &rows, interrupted, &format!("{ran} ran, {reused} reused from the folder"), charts(o))
}

/// Write the tables and plots of `rows`, print where they are (`how`: how
/// the rows came to be), and say whether every run succeeded.
fn finish(dir: &ReportDir, title: &str, meta: &Meta, rows: &[Row], interrupted: bool, how: &str, charts: Charts<'_>) -> Result<()> {
    for (name, bytes) in write_tables(title, "sweep", meta, rows, dir.path(), charts).map_err(|e| anyhow::anyhow!("sweep tables: {e}"))? {
        write_file(dir, &name, &bytes)?;
    }
    let total = meta.shard_ids().count();
    let have: std::collections::HashSet<&str> = rows.iter().map(|r| r.id.as_str()).collect();
    let missing: Vec<&MetaRun> = meta.shard_runs().filter(|r| !have.contains(r.id.as_str())).collect();
    let failed: Vec<&Row> = rows.iter().filter(|r| r.status != "ok").collect();
    let shard = match meta.shard {
        [_, 1] => String::new(),
        [i, n] => format!(", shard {i}/{n}"),
    };
    let mut text = format!("sweep {} ({title}){shard}: {} of {total} runs done ({how}), {} ok, {} failed\n", meta.hash, rows.len(), rows.len() - failed.len(), failed.len());
    tracing::info!(target: "s40::sweep", "{} of {total} runs done ({how}), {} ok, {} failed, {} missing", rows.len(), rows.len() - failed.len(), failed.len(), missing.len());
    for r in &failed {
        text += &format!("  {} {:<11} {}\n", r.id, r.status, r.error.as_deref().unwrap_or(""));
    }
    for r in &missing {
        text += &format!("  {} missing     {}\n", r.id, label(&r.settings));
    }
    // The folder says which runs it lacks (id, then settings), or that it lacks none.
    let list: String = missing.iter().map(|r| format!("{}\t{}\n", r.id, label(&r.settings))).collect();
    write_file(dir, "missing.txt", list.as_bytes())?;
    text += &format!("results in {}: sweep.csv, sweep.jsonl, sweep.md, pareto.png, axis-*.png, missing.txt\n", dir.path().display());
    out(&text)?;
    if interrupted {
        return Err(Failure::Interrupted(format!("interrupted: {} of {total} runs done; run the sweep again to go on", rows.len())).into());
    }
    if !missing.is_empty() {
        let shown: Vec<&str> = missing.iter().take(8).map(|r| r.id.as_str()).collect();
        return Err(Failure::RowsMissing(format!(
            "{} of {total} runs have no row ({}{}; their ids are in {}); {} failed",
            missing.len(),
            shown.join(", "),
            if missing.len() > shown.len() { ", ..." } else { "" },
            dir.path().join("missing.txt").display(),
            failed.len()
        ))
        .into());
    }
    if !failed.is_empty() {
        return Err(Failure::RunsFailed(format!("{} of {} runs failed; their rows in sweep.md say why", failed.len(), rows.len())).into());
    }
    Ok(())
}

fn charts(o: &SweepOpts) -> Charts<'_> {
    Charts { metric: o.metric.as_deref() }
}

fn progress(len: u64, skipped: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    let style = indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} runs, {per_sec}, ETA {eta} {msg}").unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    if skipped > 0 {
        bar.println(format!("{skipped} runs already in the folder: skipped (--fresh runs them again)"));
    }
    bar
}

/// `s40 sweep merge DIR... --out OUT`.
pub fn merge(dirs: &[PathBuf], out_dir: &Path, metric: Option<&str>) -> Result<()> {
    merge_all(dirs, out_dir, None, Charts { metric })
}

/// Merge the shards in `dirs` into `out_dir`; `whole`, the sweep's meta
/// when known (a job array's), counts its runs even where no shard holds them.
fn merge_all(dirs: &[PathBuf], out_dir: &Path, whole: Option<&Meta>, charts: Charts<'_>) -> Result<()> {
    let mut metas: Vec<Meta> = vec![];
    let mut rows: Vec<Row> = vec![];
    let mut seen: std::collections::HashSet<String> = Default::default();
    for d in dirs {
        let path = d.join("sweep.meta.json");
        let text = std::fs::read_to_string(&path).with_context(|| format!("{}: not a sweep folder (no sweep.meta.json)", d.display()))?;
        let meta: Meta = serde_json::from_str(&text).with_context(|| format!("{}: not a sweep's meta file", path.display()))?;
        if let Some(first) = metas.first() {
            if meta.hash != first.hash {
                bail!("{} holds sweep {} but {} holds sweep {}: shards of different sweeps do not merge", d.display(), meta.hash, dirs[0].display(), first.hash);
            }
            if meta.shard[1] != first.shard[1] {
                bail!("{} is shard {}/{} but {} is shard {}/{}: the shards of one merge are slices of one count", d.display(), meta.shard[0], meta.shard[1], dirs[0].display(), first.shard[0], first.shard[1]);
            }
        }
        if let Some(k) = metas.iter().position(|m| m.shard == meta.shard) {
            bail!("{} and {} are both shard {}/{}", dirs[k].display(), d.display(), meta.shard[0], meta.shard[1]);
        }
        let jsonl = d.join("sweep.jsonl");
        let text = std::fs::read_to_string(&jsonl).with_context(|| format!("cannot read {}", jsonl.display()))?;
        let ours: std::collections::HashSet<&str> = meta.shard_ids().collect();
        let runs = meta.index();
        for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            let r = Row::parse(line, &runs).map_err(|e| anyhow::anyhow!("{}:{}: not a row of this sweep ({e}): a torn or foreign line; run the shard again to complete it", jsonl.display(), n + 1))?;
            if !ours.contains(r.id.as_str()) {
                bail!("{}:{}: run {} is not one of shard {}/{}'s runs", jsonl.display(), n + 1, r.id, meta.shard[0], meta.shard[1]);
            }
            if seen.insert(r.id.clone()) {
                rows.push(r);
            }
        }
        metas.push(meta);
    }
    let Some(first) = metas.first() else { bail!("no shard folders to merge") };
    let meta = whole.cloned().unwrap_or_else(|| Meta { shard: [0, 1], ..first.clone() });
    let dir = ReportDir::claim(out_dir).map_err(Failure::Output)?;
    write_file(&dir, "sweep.meta.json", (serde_json::to_string_pretty(&meta)? + "\n").as_bytes())?;
    let title = meta.sweep.clone();
    finish(&dir, &title, &meta, &rows, false, &format!("merged from {}", crate::commands::plural(dirs.len(), "shard")), charts)
}

/// Wait until Slurm lists no task of job `job`; Ctrl-C stops waiting (the
/// job goes on).
fn wait_for(job: &str) -> Result<()> {
    let flag = interrupt_flag();
    loop {
        let q = std::process::Command::new("squeue").args(["-h", "-j", job, "-o", "%i"]).output().context("cannot run squeue")?;
        // Once the job has left Slurm's memory, squeue refuses its id.
        if !q.status.success() || String::from_utf8_lossy(&q.stdout).trim().is_empty() {
            return Ok(());
        }
        for _ in 0..10 {
            if flag.load(std::sync::atomic::Ordering::Relaxed) {
                return Err(Failure::Interrupted(format!("stopped waiting; job array {job} goes on (scancel {job} stops it)")).into());
            }
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
    }
}

/// Write the job-array script, submit it, and with `--wait` merge the shards.
fn submit(spec: &Path, sw: &Sweep, o: &SweepOpts, s: &SlurmOpts) -> Result<()> {
    let shards = s.shards.clamp(1, sw.runs.len().max(1));
    std::fs::create_dir_all(&o.out).with_context(|| format!("cannot create {}", o.out.display()))?;
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let exe = std::env::current_exe().context("cannot find the s40 binary")?;
    // Tasks run in this folder (--chdir), so the paths stay as given and
    // every shard names the sweep as a local run does.
    let out_abs = abs(&o.out);
    let mut script = format!(
        "#!/bin/sh\n#SBATCH --job-name=s40-sweep\n#SBATCH --array=0-{}\n#SBATCH --output={}/slurm-%A_%a.out\n#SBATCH --chdir={}\n",
        shards - 1,
        out_abs.display(),
        abs(Path::new(".")).display()
    );
    if let Some(p) = &s.partition {
        script += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &s.time {
        script += &format!("#SBATCH --time={t}\n");
    }
    for (flag, v) in [("cpus-per-task", s.cpus_per_task.map(|n| n.to_string())), ("mem", s.mem.clone()), ("account", s.account.clone()), ("qos", s.qos.clone())] {
        if let Some(v) = v {
            script += &format!("#SBATCH --{flag}={v}\n");
        }
    }
    for line in &s.sbatch {
        if line.contains('\n') || !line.starts_with('-') {
            bail!("--sbatch {line:?}: give one sbatch option, as --sbatch=--constraint=avx2");
        }
        script += &format!("#SBATCH {line}\n");
    }
    script += &format!(
        "# Sweep {} ({} runs) in {shards} shards; each task takes its shard from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT.\nexec '{}' sweep '{}' --out '{}/shard-'\"$SLURM_ARRAY_TASK_ID\"{}{}\n",
        sw.hash,
        sw.runs.len(),
        exe.display(),
        spec.display(),
        o.out.display(),
        o.jobs.map(|j| format!(" -j {j}")).unwrap_or_default(),
        if o.fresh { " --fresh" } else { "" }
    );
    let script_path = o.out.join("sweep.sbatch");
    std::fs::write(&script_path, &script).map_err(|e| Failure::Output(std::io::Error::new(e.kind(), format!("{}: {e}", script_path.display()))))?;
    let result = std::process::Command::new("sbatch").arg("--parsable").arg(&script_path).output().context("cannot run sbatch (is Slurm installed and on the PATH?)")?;
    // `--parsable` prints "JOBID" or "JOBID;CLUSTER".
    let job = String::from_utf8_lossy(&result.stdout).trim().split(';').next().unwrap_or_default().to_string();
    if !result.status.success() || job.is_empty() {
        bail!("sbatch refused {}: {}", script_path.display(), String::from_utf8_lossy(&result.stderr).trim());
    }
    out(&format!("submitted job array {job}: {}, script {}\n", crate::commands::plural(shards, "task"), script_path.display()))?;
    if !s.wait {
        out(&format!("when it ends: s40 sweep merge {}/shard-* --out {}\n", o.out.display(), o.out.display()))?;
        return Ok(());
    }
    out(&format!("waiting for job array {job} (squeue -j {job} shows it, scancel {job} stops it)\n"))?;
    wait_for(&job)?;
    // A task that never ran (cancelled, failed before its first row) left
    // no shard: the merge goes on without it, and names the runs it lacks.
    let (dirs, lost): (Vec<PathBuf>, Vec<PathBuf>) = (0..shards).map(|k| o.out.join(format!("shard-{k}"))).partition(|d| d.join("sweep.meta.json").is_file());
    for d in &lost {
        out(&format!("{}: no shard: its task did not run or ended before writing one\n", d.display()))?;
    }
    if dirs.is_empty() {
        return Err(Failure::RowsMissing(format!("no task of job array {job} wrote its shard: all {} runs have no row", sw.runs.len())).into());
    }
    merge_all(&dirs, &o.out, Some(&Meta::of(sw, [0, 1])), charts(o))
}
