//! [`dump`]: every core's state where a run stopped (a deadlock, a trap, the
//! step limit, Ctrl-C), as text and as JSON, from the engine's state as it
//! stands.
//!
//! Each core is shown at its own local time: on a deadlock or a trap every
//! core is parked or at the trap, so that is one instant; at the step limit
//! or an interrupt, cores that were computing stand where they had run to
//! (up to one run-ahead past the stop). `s40 debug` shows one instant.

use crate::chip::waiting;
use crate::view::{CoreView, Status};
use s40_engine::{CoreId, SimError, Simulation};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::fmt::Write as _;

/// Every core of `sim`, stopped by `stop`: (text, JSON).
pub fn dump(sim: &Simulation, file: &str, stop: &SimError) -> (String, Value) {
    let step_ps = sim.profile().step_ps;
    let board = sim.board();
    // The end of a run books every wait up to the end; a deadlock's report
    // kept when each stuck core arrived.
    let since: HashMap<CoreId, s40_core::Picos> = match stop {
        SimError::Deadlock(d) => d.blocked.iter().map(|b| (b.core, b.since)).collect(),
        _ => HashMap::new(),
    };
    let trapped = match stop {
        SimError::Trap { label, trap, .. } => board.ids().find(|&c| board.label(c) == *label).map(|c| (c, *trap)),
        _ => None,
    };
    let views: Vec<CoreView> = board
        .ids()
        .map(|c| {
            let st = sim.inspect(c);
            // A core that reached an access the engine had not handled yet
            // has no wait: it waits from its local time.
            let wait = st.wait.or_else(|| st.core.pending().map(|req| (st.now, req)));
            let status = match (trapped, wait) {
                (Some((t, trap)), _) if t == c => Status::Trapped(trap),
                (_, Some((s, req))) => waiting(sim, c, since.get(&c).copied().unwrap_or(s), req),
                _ if st.now == s40_core::Picos::ZERO && st.counts.iter().all(|&n| n == 0) => Status::NotStarted,
                _ => Status::Computing,
            };
            CoreView {
                id: c,
                name: board.name(c),
                label: board.label(c),
                role: st.role.map(str::to_string),
                local: st.now,
                status,
                core: st.core.clone(),
                opcodes: st.counts.iter().sum(),
                source: st.source.cloned(),
            }
        })
        .collect();
    let mut text = format!("{file}: {stop}\n\n");
    let quiet = |v: &CoreView| v.role.is_none() && matches!(v.status.letter(), 'i' | '-');
    for v in views.iter().filter(|v| !quiet(v)) {
        text.push_str(&v.text(step_ps, v.role.is_some()));
        text.push('\n');
    }
    for (letter, what) in [('i', "idle, without a program, waiting for code"), ('-', "without a program, not started")] {
        let names: Vec<&str> = views.iter().filter(|v| quiet(v) && v.status.letter() == letter).map(|v| v.name.as_str()).collect();
        if !names.is_empty() {
            let _ = writeln!(text, "{what}: cores {}", names.join(" "));
        }
    }
    let json = json!({
        "file": file,
        "stopped": stop.to_string(),
        "step": sim.now().0 / step_ps.max(1),
        "cores": views.iter().map(|v| v.json(step_ps)).collect::<Vec<_>>(),
        "cycles": match stop {
            SimError::Deadlock(d) => d.cycles.iter().map(|c| c.iter().map(|&id| board.name(id)).collect::<Vec<_>>()).collect(),
            _ => vec![],
        },
    });
    (text, json)
}
