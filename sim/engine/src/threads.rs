//! The direct engine on several threads: a board's chips in groups, one
//! thread a group, joined where a SerDes link crosses from group to group.
//!
//! Heads up! read the crate docs ("Two engines", "Boards") and module
//! `direct` first.
//!
//! Why threads give the one-thread result: the direct engine already runs
//! the cores in no particular order, because a point-to-point rendezvous's
//! times follow from the two local clocks (a Kahn network). Each thread runs
//! a copy of the board in which it moves only its group's cores, exactly as
//! the one-thread engine does. A core reaching a SerDes port whose partner
//! is in another group looks in the shared mailbox: when the partner is
//! parked there on the matching access, the core completes its own side of
//! the rendezvous and posts the partner's side (the word, the transfer's
//! start and end) to the partner's thread, which books it as `pass` books
//! that side (`Simulation::taken`, `Simulation::deliver`); else the core
//! parks in the mailbox. A multiport access on such a port hands the run
//! over when it could meet a partner, as on one thread. The run is over when
//! every thread has nothing ready and nothing posted; the copies' cores,
//! devices and counts then go back into the board, which ends the run as
//! one thread does (finished, deadlocked or limited).
//!
//! When it applies: a board of more than one chip on the direct engine, with
//! an observer that ignores events ([`crate::Observer::ignores_events`]:
//! events from several threads have no order to give), and no happens-before
//! graph, traffic log or resume notes being kept. Else the run is one thread.
//!
//! What a group is: chips kept together ([`crate::ChipBuilder::thread_atoms`]:
//! chips a placement's links join) go whole into one group; the groups are
//! runs of them in board order, at most as many as threads, the largest as
//! small as it can be (3 parts of 4 chips on 2 threads: 8 and 4 chips). A SerDes word
//! between groups costs a lock and a wake-up, so a chain whose every word
//! crosses gains little; parts that share nothing gain the most.

use crate::event::{Endpoint, NoObserver};
use crate::grid::CoreId;
use crate::sim::{Finished, Halt, Link, Outcome, Simulation, Wait};
use crate::SimError;
use s40_core::{Picos, PortRequest};
use s40_isa::{Port, PortSet, Word};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};

/// The other side of a rendezvous a thread completed, for the partner's
/// thread to book.
#[derive(Clone, Copy, Debug)]
enum Half {
    /// Core `core` reads `value`, written by `from`, on `port`.
    Read { core: u16, port: Port, from: Endpoint, value: Word, start: Picos, done: Picos },
    /// Core `core`'s write on `port` was taken.
    Write { core: u16, port: Port, start: Picos, done: Picos },
}

impl Half {
    fn core(self) -> usize {
        match self {
            Half::Read { core, .. } | Half::Write { core, .. } => core as usize,
        }
    }
}

/// What the threads share, under one lock.
#[derive(Debug, Default)]
struct Mailbox {
    /// Cores parked on a port whose partner is in another group, by
    /// (core, port index).
    parked: HashMap<(u16, u8), Wait>,
    /// Each group's posted halves, not yet booked.
    inbox: Vec<Vec<Half>>,
    /// Groups with nothing ready, waiting for a half.
    waiting: usize,
    /// The run is over (every group quiet, or one stopped).
    over: bool,
}

#[derive(Debug)]
pub(crate) struct Shared {
    mailbox: Mutex<Mailbox>,
    wake: Condvar,
    /// Raised with `over`, for threads still computing.
    pub(crate) stop: AtomicBool,
    groups: usize,
}

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, Mailbox> {
        self.mailbox.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// End the run for every thread.
    fn end(&self) {
        self.lock().over = true;
        self.stop.store(true, Ordering::Relaxed);
        self.wake.notify_all();
    }
}

/// A copy's place in a threaded run: its group, every core's group, the mailbox.
#[derive(Clone, Debug)]
pub(crate) struct Remote {
    group: u16,
    group_of: Arc<[u16]>,
    pub(crate) shared: Arc<Shared>,
}

impl Remote {
    /// True when core `n` is another group's.
    #[inline(always)]
    pub(crate) fn is_away(&self, n: usize) -> bool {
        self.group_of[n] != self.group
    }
}

/// How one thread's run ended.
enum GroupEnd {
    Quiet,
    Halted(Halt),
}

impl Simulation {
    /// The groups a threaded run would use (each a list of chips), or
    /// `None` when the run is one thread (see the module docs).
    fn thread_groups(&self) -> Option<Vec<Vec<usize>>> {
        let chips = self.board.chips.len();
        if self.threads < 2 || chips < 2 || self.recorder.is_some() || self.traffic.is_some() || self.resumes.is_some() {
            return None;
        }
        // Each chip in its first atom that lists it; chips no atom lists alone.
        let mut covered = std::collections::HashSet::new();
        let mut atoms: Vec<Vec<usize>> = self.atoms.iter().map(|a| a.iter().copied().filter(|&k| k < chips && covered.insert(k)).collect()).collect();
        atoms.extend((0..chips).filter(|&k| covered.insert(k)).map(|k| vec![k]));
        atoms.retain(|a| !a.is_empty());
        // Contiguous runs of atoms, as few chips in the largest as can be.
        let pack = |most: usize| {
            let mut groups: Vec<Vec<usize>> = vec![vec![]];
            for atom in &atoms {
                if groups.last().is_some_and(|g| !g.is_empty() && g.len() + atom.len() > most) {
                    groups.push(vec![]);
                }
                if let Some(g) = groups.last_mut() {
                    g.extend(atom);
                }
            }
            groups
        };
        let widest = atoms.iter().map(Vec::len).max().unwrap_or(1);
        let most = (widest..=chips).find(|&m| pack(m).len() <= self.threads).unwrap_or(chips);
        let mut groups = pack(most);
        groups.retain(|g| !g.is_empty());
        (groups.len() > 1).then_some(groups)
    }

    /// Run on the direct engine with a thread a group of chips, when the
    /// run may ([`Simulation::thread_groups`]); `None`: it may not, and the
    /// caller runs it on one thread. Otherwise as [`Simulation::run_direct`].
    pub(crate) fn run_threaded(&mut self, silent: bool) -> Option<Option<Result<Finished, SimError>>> {
        if !silent {
            return None;
        }
        let groups = self.thread_groups()?;
        if std::mem::take(&mut self.preempted) {
            // As on one thread: a core saw the interrupt flag and posted its continuation.
            return Some(Some(Err(SimError::Interrupted { time: self.end_time() })));
        }
        let cores_a_chip = self.board.grid.len();
        let mut group_of = vec![0u16; self.nodes.len()];
        for (k, g) in groups.iter().enumerate() {
            for &chip in g {
                group_of[chip * cores_a_chip..(chip + 1) * cores_a_chip].fill(k as u16);
            }
        }
        let group_of: Arc<[u16]> = group_of.into();
        // A run going on after an interrupt: cores parked on a port whose
        // partner is in another group wait in the mailbox.
        let mut parked = HashMap::new();
        for (c, node) in self.nodes.iter().enumerate() {
            let Some(w) = node.wait else { continue };
            let (PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. }) = w.req else { continue };
            for q in self.live(c, ports).iter() {
                if matches!(node.links[q.index()], Link::Core(n, _) if group_of[n as usize] != group_of[c]) {
                    parked.insert((c as u16, q.index() as u8), w);
                }
            }
        }
        let shared = Arc::new(Shared {
            mailbox: Mutex::new(Mailbox { parked, inbox: vec![vec![]; groups.len()], ..Mailbox::default() }),
            wake: Condvar::new(),
            stop: AtomicBool::new(false),
            groups: groups.len(),
        });
        // The copies need neither the chip as built nor each other's cores'
        // continuations.
        let snapshot = self.snapshot.take();
        let first = !self.started;
        self.started = true;
        self.threads_used = groups.len();
        let ready = std::mem::take(&mut self.ready);
        let mut copies: Vec<Simulation> = (0..groups.len())
            .map(|k| {
                let mut s = self.clone();
                s.ready = ready.iter().copied().filter(|r| group_of[r.core as usize] == k as u16).collect();
                s.remote = Some(Remote { group: k as u16, group_of: group_of.clone(), shared: shared.clone() });
                s
            })
            .collect();
        let ends: Vec<GroupEnd> = std::thread::scope(|scope| {
            let handles: Vec<_> = copies
                .iter_mut()
                .map(|s| {
                    let shared = shared.clone();
                    scope.spawn(move || {
                        // A thread that panics ends the run for the others,
                        // which would wait for it forever; the panic goes on.
                        let end = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| s.run_group(first)));
                        if end.is_err() {
                            shared.end();
                        }
                        end
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap_or_else(Err).unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
        });
        let (before, met_before) = (self.transfers, self.met_in_runs);
        for (k, copy) in copies.into_iter().enumerate() {
            let mine = |c: usize| group_of[c] == k as u16;
            for (c, node) in copy.nodes.into_iter().enumerate() {
                if mine(c) {
                    self.nodes[c] = node;
                }
            }
            for (d, dev) in copy.devices.into_iter().enumerate() {
                if mine(dev.core as usize) {
                    self.devices[d] = dev;
                }
            }
            self.transfers += copy.transfers - before;
            self.met_in_runs += copy.met_in_runs - met_before;
            self.beyond |= copy.beyond;
            self.preempted |= copy.preempted;
            self.ready.extend(copy.ready);
            if self.handover.is_none() {
                self.handover = copy.handover;
            }
        }
        self.snapshot = snapshot;
        let halves: Vec<Half> = std::mem::take(&mut shared.lock().inbox).into_iter().flatten().collect();
        let mut halt = ends.into_iter().find_map(|e| match e {
            GroupEnd::Halted(h) => Some(h),
            GroupEnd::Quiet => None,
        });
        // Halves posted to a thread that had stopped: booked here, on the
        // whole board, which a later run goes on with.
        for h in halves {
            if let Err(e) = self.book(h).halt() {
                halt.get_or_insert(e);
            }
        }
        if matches!(halt, Some(Halt::Handover)) {
            // Which thread met its hand-over first is a matter of timing: the
            // run starts again on one thread, which hands over where, and
            // why, one thread does (the reference engine then runs it).
            if let Some(built) = self.snapshot.take() {
                let interrupt = self.interrupt.take();
                *self = (*built).clone();
                self.snapshot = Some(built);
                self.interrupt = interrupt;
                self.threads = 1;
                self.direct = true;
                return None;
            }
        }
        Some(match halt {
            Some(h) => self.halted(h),
            None => self.end_direct(),
        })
    }

    /// One thread's run: start its cores when the run is new, then run what
    /// is ready, book what other threads post, until the run is over.
    fn run_group(&mut self, first: bool) -> GroupEnd {
        let Some(remote) = self.remote.clone() else { return GroupEnd::Quiet };
        let shared = &remote.shared;
        let halt = |h: Halt| {
            shared.end();
            GroupEnd::Halted(h)
        };
        if first {
            for c in (0..self.nodes.len()).filter(|&c| !remote.is_away(c)) {
                if let Err(h) = self.resume(c).halt() {
                    return halt(h);
                }
            }
        }
        loop {
            if let Err(h) = self.drain(&mut NoObserver, Some(&shared.stop)) {
                // Stopped: another thread ended the run, and says why.
                return match h {
                    Halt::Stopped => GroupEnd::Quiet,
                    h => halt(h),
                };
            }
            let halves = {
                let mut m = shared.lock();
                loop {
                    if m.over {
                        return GroupEnd::Quiet;
                    }
                    let mine = std::mem::take(&mut m.inbox[remote.group as usize]);
                    if !mine.is_empty() {
                        break mine;
                    }
                    if m.waiting + 1 == shared.groups && m.inbox.iter().all(Vec::is_empty) {
                        m.over = true;
                        shared.wake.notify_all();
                        return GroupEnd::Quiet;
                    }
                    if self.interrupt.as_ref().is_some_and(|f| f.load(Ordering::Relaxed)) {
                        drop(m);
                        return halt(Halt::Interrupted);
                    }
                    m.waiting += 1;
                    // Woken by a half or the run's end; a look at the
                    // interrupt flag every 50 ms while waiting.
                    m = shared.wake.wait_timeout(m, std::time::Duration::from_millis(50)).map_or_else(|e| e.into_inner().0, |(m, _)| m);
                    m.waiting -= 1;
                }
            };
            for h in halves {
                if let Err(h) = self.book(h).halt() {
                    return halt(h);
                }
            }
        }
    }

    /// Book the half another thread posted, and resume its core.
    fn book(&mut self, h: Half) -> Outcome {
        match h {
            Half::Read { core, port, from, value, start, done } => self.deliver(from, core as usize, port, value, start, done, &mut NoObserver),
            Half::Write { core, port, start, done } => self.taken(core as usize, port, start, done),
        }
        self.resume(h.core())
    }

    /// True when port `p` of core `c` leads to a core of another group.
    #[inline(always)]
    pub(crate) fn is_away(&self, c: usize, p: Port) -> bool {
        match (&self.remote, self.nodes[c].links[p.index()]) {
            (Some(r), Link::Core(n, _)) => r.is_away(n as usize),
            _ => false,
        }
    }

    /// Core `c`, at `t`, reaches `req` on `live`, which holds a port whose
    /// partner is in another group (the mailbox's side of
    /// `arrive_direct`): meet the partner parked there, or park.
    pub(crate) fn arrive_away(&mut self, c: usize, req: PortRequest, live: PortSet, t: Picos) -> Outcome {
        let Some(remote) = self.remote.clone() else { return Outcome::Done };
        let reading = matches!(req, PortRequest::Read { .. });
        let mut m = remote.shared.lock();
        let parked_partner = |m: &Mailbox, q: Port| match self.nodes[c].links[q.index()] {
            Link::Core(n, theirs) if remote.is_away(n as usize) => m.parked.get(&(n, theirs.index() as u8)).copied().map(|w| (n as usize, theirs, w)),
            _ => None,
        };
        let meets = |w: &Wait, theirs: Port| match w.req {
            PortRequest::Write { ports, .. } => reading && ports.contains(theirs),
            PortRequest::Read { ports, .. } => !reading && ports.contains(theirs),
            _ => false,
        };
        let Some(p) = live.only() else {
            // A multiport access: as on one thread, it hands over when it
            // could meet a partner; else it waits on every port. The lock is
            // held throughout, so a partner cannot park unseen meanwhile.
            let away = live.iter().any(|q| parked_partner(&m, q).is_some_and(|(_, theirs, w)| meets(&w, theirs)));
            let here = PortSet::from_bits(live.iter().filter(|&q| !self.is_away(c, q)).fold(0, |bits, q| bits | PortSet::single(q).bits()));
            if away || self.could_meet(c, here, reading) {
                drop(m);
                return self.hand_over(c, if reading { "reads from several live ports" } else { "writes to several live ports" });
            }
            for q in live.iter().filter(|&q| self.is_away(c, q)) {
                m.parked.insert((c as u16, q.index() as u8), Wait { since: t, req });
            }
            return Outcome::Done;
        };
        let Some((n, q, w)) = parked_partner(&m, p).filter(|(_, q, w)| meets(w, *q)) else {
            m.parked.insert((c as u16, p.index() as u8), Wait { since: t, req });
            return Outcome::Done;
        };
        let their = match w.req {
            PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. } => ports,
            _ => PortSet::from_bits(0),
        };
        if self.live(n, their).is_multi() {
            drop(m);
            return self.hand_over(n, if reading { "writes to several live ports" } else { "reads from several live ports" });
        }
        m.parked.remove(&(n as u16, q.index() as u8));
        let start = t.max(w.since) + self.wire(c, p);
        let done = start + Picos(self.profile.classes.memory.ps);
        let half = match (req, w.req) {
            (PortRequest::Write { value, .. }, _) => {
                self.taken(c, p, start, done);
                Half::Read { core: n as u16, port: q, from: Endpoint::Core(CoreId(c as u16), p), value, start, done }
            }
            (_, PortRequest::Write { value, .. }) => {
                self.deliver(Endpoint::Core(CoreId(n as u16), q), c, p, value, start, done, &mut NoObserver);
                Half::Write { core: n as u16, port: q, start, done }
            }
            _ => return Outcome::Done,
        };
        m.inbox[remote.group_of[n] as usize].push(half);
        drop(m);
        remote.shared.wake.notify_all();
        self.resume(c)
    }
}
