//! `s40 debug`: a debugger session on a run file, placement or scenario (or
//! one core of a recording), driven from a terminal (line editing and
//! history), a command file or stdin; `s40 replay`; and what `s40 run
//! --record` and `--dump-on-stop` write.

use crate::commands::{input, interrupt_flag, load, out, prepare, Failure};
use anyhow::{anyhow, bail, Context, Result};
use s40_debug::{Chip, Recording, Replay, Session, Target};
use s40_engine::{Observer, Simulation};
use s40_reports::group;
use s40_scenarios::{Experiment, Measured};
use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

/// Options of `s40 debug`.
#[derive(Debug)]
pub struct DebugOpts {
    /// The file to debug.
    pub file: Option<PathBuf>,
    /// Commands from this file instead of the terminal.
    pub commands: Option<PathBuf>,
    /// Answers as JSON, one object a line.
    pub json: bool,
    /// Image folder of a stereo scenario.
    pub data: Option<PathBuf>,
    /// A placement to run the scenario on.
    pub placement: Option<PathBuf>,
    /// A profile to run on.
    pub profile: Option<String>,
    /// A step limit.
    pub step_limit: Option<u64>,
}

/// Where command lines come from.
enum Lines {
    Script(Vec<String>),
    /// The editor, and the last command (an empty line repeats it).
    Terminal(Box<rustyline::DefaultEditor>, String),
}

impl Lines {
    fn open(commands: Option<&Path>) -> Result<Lines> {
        if let Some(path) = commands {
            let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
            return Ok(Lines::Script(text.lines().rev().map(str::to_string).collect()));
        }
        if std::io::stdin().is_terminal() {
            let editor = rustyline::DefaultEditor::new().context("cannot start line editing on this terminal")?;
            return Ok(Lines::Terminal(Box::new(editor), String::new()));
        }
        let lines: Vec<String> = std::io::stdin().lock().lines().collect::<std::io::Result<_>>().context("cannot read commands from stdin")?;
        Ok(Lines::Script(lines.into_iter().rev().collect()))
    }

    /// The next line, `None` at the end.
    fn next(&mut self) -> Option<String> {
        match self {
            Lines::Script(v) => v.pop(),
            Lines::Terminal(ed, last) => loop {
                match ed.readline("(s40) ") {
                    Ok(line) if line.trim().is_empty() => return Some(last.clone()),
                    Ok(line) => {
                        let _ = ed.add_history_entry(line.as_str());
                        last.clone_from(&line);
                        return Some(line);
                    }
                    Err(rustyline::error::ReadlineError::Interrupted) => continue,
                    Err(_) => return None,
                }
            },
        }
    }

    fn echoes(&self) -> bool {
        matches!(self, Lines::Script(_))
    }
}

/// Drive `session` from `lines`; the number of commands that failed.
fn drive<T: Target>(session: &mut Session<T>, lines: &mut Lines, json: bool) -> Result<usize> {
    let mut failed = 0;
    while let Some(line) = lines.next() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if lines.echoes() && !json {
            out(&format!("(s40) {line}\n"))?;
        }
        let answer = session.execute(line);
        interrupt_flag().store(false, Ordering::Relaxed);
        match answer {
            Ok(a) => {
                match json {
                    true => out(&format!("{}\n", serde_json::json!({"command": line, "ok": true, "answer": a.json})))?,
                    false if a.text.is_empty() => {}
                    false => out(&format!("{}\n", a.text))?,
                }
                if a.quit {
                    break;
                }
            }
            Err(e) => {
                failed += 1;
                match json {
                    true => out(&format!("{}\n", serde_json::json!({"command": line, "ok": false, "error": e.0})))?,
                    false => out(&format!("error: {e}\n"))?,
                }
            }
        }
    }
    Ok(failed)
}

/// Which core of a recording, and a program to put in its place.
#[derive(Debug)]
pub struct Pick {
    /// By role.
    pub role: Option<String>,
    /// By core name.
    pub core: Option<String>,
    /// A run file or scenario to take the core's program from.
    pub with: Option<PathBuf>,
}

/// Refuse an output path whose folder does not exist (a typo would make one).
fn check_folder(flag: &str, path: &Path) -> Result<()> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) if !d.is_dir() => bail!("{flag} {}: no folder {}", path.display(), d.display()),
        _ => Ok(()),
    }
}

/// Run `sim` as `exp` asks, recording its traffic into `record` and, if it
/// stops badly, writing every core's state to `dump` (.json and .txt).
pub(crate) fn run_kept<O: Observer>(exp: &Experiment, mut sim: Simulation, record: Option<&Path>, dump: Option<&Path>, obs: &mut O) -> Result<Measured> {
    if let Some(p) = record {
        check_folder("--record", p)?;
    }
    if let Some(p) = dump {
        check_folder("--dump-on-stop", p)?;
    }
    let start = record.map(|_| {
        sim.record_traffic();
        s40_debug::recording::start_states(&sim)
    });
    let m = exp.run_in(&mut sim, obs);
    if let (Some(path), Some(start)) = (record, start) {
        let ended = s40_scenarios::experiment::status(m.stop.as_ref());
        let rec = Recording::of(&mut sim, start, &exp.file, ended).ok_or_else(|| anyhow!("the run kept no traffic log"))?;
        let bytes = rec.encode();
        write_file(path, &bytes)?;
        let bytes = bytes.len();
        let per = match sim.transfers() {
            0 => String::new(),
            words => format!(", {:.2} MB per million words", bytes as f64 / words as f64),
        };
        let _ = writeln!(
            std::io::stderr(),
            "recorded {} accesses of {} cores ({} words moved) to {}: {:.1} MB{per}",
            group(rec.accesses()),
            rec.header.cores.len(),
            group(sim.transfers()),
            path.display(),
            bytes as f64 / 1e6
        );
    }
    if let (Some(path), Some(stop)) = (dump, &m.stop) {
        let (text, json) = s40_debug::dump(&sim, &exp.file, stop);
        let name = path.display().to_string();
        let base = name.strip_suffix(".json").or_else(|| name.strip_suffix(".txt")).unwrap_or(&name);
        let (jp, tp) = (PathBuf::from(format!("{base}.json")), PathBuf::from(format!("{base}.txt")));
        let json = serde_json::to_string_pretty(&json)? + "\n";
        write_file(&jp, json.as_bytes())?;
        write_file(&tp, text.as_bytes())?;
        let _ = writeln!(std::io::stderr(), "every core's state where the run stopped: {} and {}", tp.display(), jp.display());
    }
    Ok(m)
}

/// Write `bytes` to `path` whole or not at all.
fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).ok_or_else(|| anyhow!("{}: not a file name", path.display()))?;
    s40_reports::write::atomic(dir, name, bytes).map_err(|e| Failure::Output(e).into())
}

/// The replay of core `pick` of the recording at `path`.
fn open_replay(path: &Path, pick: &Pick, data: Option<&Path>) -> Result<(Recording, Replay, Option<String>)> {
    let rec = Recording::read(path)?;
    let i = rec.find(pick.role.as_deref(), pick.core.as_deref()).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let log = rec.accesses_of(i).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let info = rec.header.cores[i].clone();
    let mut changed = None;
    let program = match &pick.with {
        Some(file) => {
            let exp = load(&input(Some(file), false)?, data)?;
            let sim = exp.build()?;
            let board = sim.board();
            let c = board
                .ids()
                .find(|&c| match &info.role {
                    Some(r) => sim.inspect(c).role == Some(r.as_str()),
                    None => board.name(c) == info.name,
                })
                .ok_or_else(|| anyhow!("{}: no core {} to take the program from", file.display(), info.title()))?;
            let st = sim.inspect(c);
            let differ = (0..64).filter(|&w| st.core.ram(w).get() != info.ram[w]).count();
            changed = Some(match differ {
                0 => format!("the program {} gives core {} is the recorded one", file.display(), info.title()),
                n => format!("the program {} gives core {} differs from the recorded one in {n} of 64 RAM words", file.display(), info.title()),
            });
            Some((st.core.clone(), st.source.cloned()))
        }
        None => None,
    };
    let step_ps = rec.header.step_ps;
    Ok((rec, Replay::new(info, log, step_ps, program), changed))
}

/// `s40 replay`.
pub fn replay(path: &Path, pick: &Pick, json: bool, data: Option<&Path>) -> Result<()> {
    let (rec, mut r, changed) = open_replay(path, pick, data)?;
    let info = r.info().clone();
    let o = r.run_to_end();
    let step = |ps: u64| ps / rec.header.step_ps.max(1);
    // A trap is the same when the recorded run stopped on it too.
    let trap_as_recorded = o.trapped.as_ref().is_some_and(|t| rec.header.ended.contains(t.as_str()));
    let same = o.departed.is_none()
        && (o.trapped.is_none() || trap_as_recorded)
        && o.accesses as u64 == info.accesses
        && o.opcodes == info.opcodes
        && o.end.0 == info.end_ps
        && o.port_fetches == info.port_fetches;
    if json {
        out(&format!(
            "{}\n",
            serde_json::json!({
                "core": info.name, "role": info.role, "recorded_from": rec.header.file, "program": changed,
                "replay": {"accesses": o.accesses, "opcodes": o.opcodes, "end_step": step(o.end.0), "port_fetches": o.port_fetches},
                "full_run": {"accesses": info.accesses, "opcodes": info.opcodes, "end_step": step(info.end_ps), "port_fetches": info.port_fetches},
                "same": same, "departed": o.departed, "trapped": o.trapped,
            })
        ))?;
    } else {
        let mut s = format!("replay of core {} against its traffic in {} (recorded from {}, which {})\n", info.title(), path.display(), rec.header.file, rec.header.ended);
        if let Some(c) = &changed {
            s.push_str(&format!("  {c}\n"));
        }
        if info.role.is_none() {
            s.push_str("  (a core without a program: it only waits for code)\n");
        }
        s.push_str(&format!("  {:<14}{:>16}{:>16}\n", "", "replay", "full run"));
        for (what, a, b) in [
            ("accesses", o.accesses as u64, info.accesses),
            ("opcodes", o.opcodes, info.opcodes),
            ("end step", step(o.end.0), step(info.end_ps)),
            ("port fetches", o.port_fetches, info.port_fetches),
        ] {
            s.push_str(&format!("  {what:<14}{:>16}{:>16}{}\n", group(a), group(b), if a == b { "" } else { "  differs" }));
        }
        match (&o.departed, &o.trapped, same) {
            (Some(why), _, _) => s.push_str(&format!("  {why}\n")),
            (_, Some(t), true) => s.push_str(&format!("  the replay trapped where the full run did: {t}\n")),
            (_, Some(t), false) => s.push_str(&format!("  the replay trapped: {t}\n")),
            (_, _, true) => s.push_str("  the same opcodes, steps and words as in the full run\n"),
            (_, _, false) => s.push_str("  the replay ended otherwise than the full run\n"),
        }
        out(&s)?;
    }
    match (o.departed, same) {
        (Some(why), _) => Err(Failure::Mismatch(why).into()),
        (None, false) => Err(Failure::Mismatch(format!("the replay of core {} differs from the full run", info.title())).into()),
        (None, true) => Ok(()),
    }
}

/// `s40 debug --replay`.
pub fn debug_replay(path: &Path, pick: &Pick, o: &DebugOpts) -> Result<()> {
    let (_, r, changed) = open_replay(path, pick, o.data.as_deref())?;
    let mut lines = Lines::open(o.commands.as_deref())?;
    if let Some(c) = &changed {
        out(&format!("{c}\n"))?;
    }
    if !lines.echoes() {
        let _ = writeln!(std::io::stderr(), "s40 debug: core {} of {} alone against its traffic; `help` lists the commands", r.info().title(), path.display());
    }
    let colour = !lines.echoes() && std::io::stdout().is_terminal();
    let mut session = Session::new(r, vec![], colour);
    finish(drive(&mut session, &mut lines, o.json)?, o)
}

fn finish(failed: usize, o: &DebugOpts) -> Result<()> {
    if failed > 0 {
        bail!("{}: {failed} debugger command(s) failed", o.commands.as_ref().map_or("stdin".to_string(), |p| p.display().to_string()));
    }
    Ok(())
}

/// `s40 debug`.
pub fn debug(o: &DebugOpts) -> Result<()> {
    let Some(file) = &o.file else { bail!("s40 debug: give a run file, placement or scenario, or --replay REC") };
    let (i, exp) = prepare(Some(file), false, o.placement.as_deref(), o.data.as_deref(), o.profile.as_deref(), o.step_limit)?;
    let sim = exp.build()?;
    let links = exp.scenario.chip().links.iter().map(|l| (l.name.clone(), l.path.clone())).collect();
    let chip = Chip::new(sim, interrupt_flag());
    let mut lines = Lines::open(o.commands.as_deref())?;
    let colour = !lines.echoes() && std::io::stdout().is_terminal();
    let mut session = Session::new(chip, links, colour);
    if !lines.echoes() {
        let _ = writeln!(std::io::stderr(), "s40 debug {}: stopped at step 0; `help` lists the commands", i.file.name);
    }
    finish(drive(&mut session, &mut lines, o.json)?, o)
}
