//! Placement search: the roles a placement leaves free (no `core`) get cores
//! by simulated annealing over a proxy cost, under the placement rules (one
//! role a core, devices on edge cores with an outward side each, plain links
//! between neighbours). Pinned roles (those with a `core`) stay put.
//!
//! The proxy, per link between roles at Manhattan distance `d`:
//! * a plain link must join neighbours: `penalty × (d − 1)`;
//! * a directed link needs at least `d − 1` relays, each moving every word of
//!   the link once more and costing a core: `(d − 1) × (words + relay)`, where
//!   `words` is the link's traffic (mean 1 over the links, from a probe run,
//!   or 1 each before there is one) and `relay` what a relay core costs
//!   beside its traffic;
//!
//! and per device role, `penalty` for every device its core has no outward
//! side for. Manhattan distance is a lower bound on a routed link's length:
//! the search does not route, so a candidate is legal only once
//! [`Placement::load`] has routed it, which the caller does with the
//! candidates in proxy order.
//!
//! A move takes a free role to another core it may take (an edge core, for a
//! role with devices), swapping with the free role there, if any. The
//! temperature falls geometrically from `4` to `0.01` over the moves; each
//! restart keeps the cheapest state it saw. Restart `k` draws from its own
//! generator (xorshift, seeded from the seed and `k`), so results do not
//! depend on how many threads run the restarts.

use crate::error::MapError;
use crate::loaded::{key_err, ProgramSource};
use crate::placement::{resolve_ports, writer_of, Links, Placement};
use rand::{RngExt, SeedableRng};
use rand_xorshift::XorShiftRng;
use s40_engine::{ChipProfile, CoreId, Grid, Side};
use std::sync::atomic::{AtomicBool, Ordering};

/// What one broken rule costs in the proxy, in units of a link's mean traffic.
pub const PENALTY: f64 = 8.0;

/// A link between two roles, by role index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SearchLink {
    /// One role (the writer, for a directed link).
    pub a: usize,
    /// The other.
    pub b: usize,
    /// Whether relays may carry it (it says which way words go).
    pub directed: bool,
}

impl SearchLink {
    /// Whether it joins roles `a` and `b`, either way round.
    fn joins(&self, a: usize, b: usize) -> bool {
        (self.a == a && self.b == b) || (self.a == b && self.b == a)
    }
}

/// A placement as the search sees it: roles, pins, devices and links.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The chip's grid.
    pub grid: Grid,
    /// Role names, in name order.
    pub roles: Vec<String>,
    /// Each role's pinned core, if it has one.
    pub pinned: Vec<Option<CoreId>>,
    /// Links between roles.
    pub links: Vec<SearchLink>,
    /// Devices per role.
    devices: Vec<usize>,
    /// The cores each role may take.
    allowed: Vec<Vec<CoreId>>,
    /// The same, by role and core id, for a test in constant time.
    may_take: Vec<Vec<bool>>,
    /// The links of each role.
    by_role: Vec<Vec<usize>>,
}

impl Problem {
    /// The indexes of the link between roles named `a` and `b`, either way round.
    pub fn link(&self, a: &str, b: &str) -> Option<usize> {
        let (ia, ib) = (self.roles.iter().position(|r| r == a)?, self.roles.iter().position(|r| r == b)?);
        self.links.iter().position(|l| (l.a, l.b) == (ia, ib) || (l.a, l.b) == (ib, ia))
    }

    /// The free roles.
    pub fn free(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.roles.len()).filter(|&i| self.pinned[i].is_none())
    }
}

/// What the proxy weighs: each link's traffic and a relay core's own cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Weights {
    /// Per link (as [`Problem::links`]), mean 1.
    pub words: Vec<f64>,
    /// A relay core's cost beside its traffic.
    pub relay: f64,
}

impl Weights {
    /// Every link alike.
    pub fn uniform(p: &Problem, relay: f64) -> Weights {
        Weights { words: vec![1.0; p.links.len()], relay }
    }

    /// From words counted per link, scaled to mean 1 (all alike when none
    /// moved any); `scale` multiplies them (0 ignores traffic).
    pub fn from_words(words: &[u64], scale: f64, relay: f64) -> Weights {
        let total: u64 = words.iter().sum();
        let mean = total as f64 / words.len().max(1) as f64;
        let words = words.iter().map(|&w| if total == 0 { scale } else { scale * w as f64 / mean }).collect();
        Weights { words, relay }
    }
}

/// How long and how widely to search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Anneal {
    /// Seed of every restart's generator.
    pub seed: u64,
    /// Independent searches.
    pub restarts: usize,
    /// Moves tried in each.
    pub moves: u64,
}

/// One restart's cheapest state.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// Each role's core, as [`Problem::roles`].
    pub cores: Vec<CoreId>,
    /// Its proxy cost.
    pub proxy: f64,
    /// Rules it breaks (plain links between non-neighbours, devices without
    /// an outward side); 0 for a candidate worth routing.
    pub broken: usize,
    /// Relays it needs at least (directed links' `d − 1`, summed).
    pub min_relays: usize,
}

impl Placement {
    /// The search problem of this placement (`file` names it in errors),
    /// refused when it cannot be satisfied whatever the search does: more
    /// roles than cores, pins off the grid or shared, a pinned role with
    /// devices on an inner core, two pinned roles with a plain link that are
    /// not neighbours, more device roles than edge cores.
    pub fn problem(&self, file: &str, files: &dyn ProgramSource) -> Result<Problem, MapError> {
        if let Some(board) = self.board_file() {
            return Err(key_err(
                file,
                "board".into(),
                format!("the placement is on board {board}; the search places the roles of one chip (a scenario that splits its frame over a board searches its one-chip placement)"),
            ));
        }
        let profile = crate::loaded::load_profile(file, self.profile_name(), files)?;
        let grid = profile.grid;
        let (links, device_ports) = resolve_ports(file, self)?;
        let roles: Vec<String> = self.roles().map(str::to_string).collect();
        if roles.len() > grid.len() {
            return Err(key_err(file, "roles".into(), format!("{} roles, but the chip has {} cores", roles.len(), grid.len())));
        }
        let pinned = self.pins(file, grid, &roles)?;
        let devices = self.role_devices(&roles, &device_ports);
        let (search_links, by_role) = search_links(file, grid, &roles, &pinned, &links)?;
        check_plain_chains(file, grid, &roles, &pinned, &search_links)?;
        let allowed = allowed_cores(file, &profile, &roles, &pinned, &devices)?;
        check_edge_room(file, &profile, &devices.count)?;
        let may_take = allowed.iter().map(|cores| (0..grid.len()).map(|c| cores.contains(&CoreId(c as u16))).collect()).collect();
        Ok(Problem { grid, roles, pinned, links: search_links, devices: devices.count, allowed, may_take, by_role })
    }

    /// Each role's pinned core (`roles` in order), if it has one; refused
    /// for a pin off the grid or on a core another role is pinned to.
    fn pins(&self, file: &str, grid: Grid, roles: &[String]) -> Result<Vec<Option<CoreId>>, MapError> {
        let mut pinned = vec![None; roles.len()];
        let mut taken: Vec<Option<usize>> = vec![None; grid.len()];
        for (i, r) in roles.iter().enumerate() {
            let Some(c) = self.core_of(r) else { continue };
            let key = format!("roles.{r}.core");
            if !grid.contains(CoreId(c)) {
                return Err(key_err(file, key, format!("core {c} is outside the {}-core grid", grid.len())));
            }
            if let Some(j) = taken[c as usize] {
                return Err(key_err(file, key, format!("core {c} is already pinned for role `{}`", roles[j])));
            }
            taken[c as usize] = Some(i);
            pinned[i] = Some(CoreId(c));
        }
        Ok(pinned)
    }

    /// The devices of each of `roles`, from the device ports (role, port, device).
    fn role_devices(&self, roles: &[String], device_ports: &[(String, String, String)]) -> RoleDevices {
        let mut devices = RoleDevices { count: vec![0; roles.len()], sides: vec![vec![]; roles.len()] };
        for (role, _, dev) in device_ports {
            devices.count[index_of(roles, role)] += 1;
            if let Some(s) = self.device_side(dev) {
                devices.sides[index_of(roles, role)].push(s);
            }
        }
        devices
    }

    /// This placement with every role of `p` on the core `cores` gives it.
    pub fn with_cores(&self, p: &Problem, cores: &[CoreId]) -> Placement {
        let mut out = self.clone();
        for (name, &c) in p.roles.iter().zip(cores) {
            out.set_core(name, c.0);
        }
        out
    }
}

/// The devices of each role, by role index.
struct RoleDevices {
    /// How many.
    count: Vec<usize>,
    /// The sides they name.
    sides: Vec<Vec<Side>>,
}

/// Role `name`'s index in `roles` (0 for a name it lacks).
fn index_of(roles: &[String], name: &str) -> usize {
    roles.iter().position(|r| r == name).unwrap_or(0)
}

/// The links as the search sees them (writer first), and the links of each
/// role; refused for a plain link between pinned roles that are not
/// neighbours.
fn search_links(file: &str, grid: Grid, roles: &[String], pinned: &[Option<CoreId>], links: &Links) -> Result<(Vec<SearchLink>, Vec<Vec<usize>>), MapError> {
    let mut search_links = vec![];
    let mut by_role = vec![vec![]; roles.len()];
    for ((a, b), ends) in links {
        let w = writer_of(file, a, b, ends)?;
        let (wa, wb) = if w == Some(b.as_str()) { (b, a) } else { (a, b) };
        let (ia, ib) = (index_of(roles, wa), index_of(roles, wb));
        if let (Some(ca), Some(cb), None) = (pinned[ia], pinned[ib], w) {
            if distance(grid, ca, cb) != 1 {
                let port = ends[0].port.clone();
                return Err(key_err(
                    file,
                    format!("roles.{}.ports.{port}", ends[0].role),
                    format!("`{a}` (core {ca}) and `{b}` (core {cb}) are pinned apart, but a plain link joins neighbours"),
                ));
            }
        }
        by_role[ia].push(search_links.len());
        by_role[ib].push(search_links.len());
        search_links.push(SearchLink { a: ia, b: ib, directed: w.is_some() });
    }
    Ok((search_links, by_role))
}

/// The fewest plain links of `links` between role `from` and each of the
/// `roles` roles (`usize::MAX` where no chain of them reaches).
fn plain_hops(links: &[SearchLink], roles: usize, from: usize) -> Vec<usize> {
    let mut hops = vec![usize::MAX; roles];
    hops[from] = 0;
    let mut queue = std::collections::VecDeque::from([from]);
    while let Some(r) = queue.pop_front() {
        for l in links.iter().filter(|l| !l.directed && (l.a == r || l.b == r)) {
            let o = if l.a == r { l.b } else { l.a };
            if hops[o] == usize::MAX {
                hops[o] = hops[r] + 1;
                queue.push_back(o);
            }
        }
    }
    hops
}

/// Pinned roles joined by a chain of k plain links must sit within k steps;
/// refused, naming the later role's pin, when two do not.
fn check_plain_chains(file: &str, grid: Grid, roles: &[String], pinned: &[Option<CoreId>], links: &[SearchLink]) -> Result<(), MapError> {
    for (i, ci) in pinned.iter().enumerate() {
        let Some(ci) = *ci else { continue };
        let hops = plain_hops(links, roles.len(), i);
        for (j, cj) in pinned.iter().enumerate().skip(i + 1) {
            if let (Some(cj), true) = (*cj, hops[j] != usize::MAX) {
                if distance(grid, ci, cj) as usize > hops[j] {
                    return Err(key_err(
                        file,
                        format!("roles.{}.core", roles[j]),
                        format!(
                            "`{}` (core {ci}) and `{}` (core {cj}) are {} steps apart, but {} plain link(s) join them: no placement can satisfy these pins",
                            roles[i], roles[j], distance(grid, ci, cj), hops[j]
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The cores each role may take: any, or for a role with devices an edge
/// I/O core with every outward side they name; refused for a pinned role
/// on a core it may not take.
fn allowed_cores(file: &str, profile: &ChipProfile, roles: &[String], pinned: &[Option<CoreId>], devices: &RoleDevices) -> Result<Vec<Vec<CoreId>>, MapError> {
    let grid = profile.grid;
    let mut allowed = vec![];
    for (i, r) in roles.iter().enumerate() {
        let ok: Vec<CoreId> = grid
            .ids()
            .filter(|&c| devices.count[i] == 0 || (grid.is_edge(c) && profile.is_io_core(c)))
            .filter(|&c| devices.sides[i].iter().all(|&s| grid.is_outward(c, s)))
            .collect();
        if let Some(c) = pinned[i] {
            if !ok.contains(&c) {
                let why = if devices.sides[i].is_empty() { "an inner core" } else { "a core without the outward side its device names" };
                return Err(key_err(file, format!("roles.{r}.core"), format!("core {c} is {why}, but role `{r}` has a device")));
            }
        }
        allowed.push(ok);
    }
    Ok(allowed)
}

/// Refused when more roles have devices (`devices` per role) than the chip
/// has edge I/O cores.
fn check_edge_room(file: &str, profile: &ChipProfile, devices: &[usize]) -> Result<(), MapError> {
    let grid = profile.grid;
    let device_roles = devices.iter().filter(|&&d| d > 0).count();
    let edges = grid.ids().filter(|&c| grid.is_edge(c) && profile.is_io_core(c)).count();
    if device_roles > edges {
        return Err(key_err(file, "devices".into(), format!("{device_roles} roles have devices, but the chip has {edges} edge cores for them")));
    }
    Ok(())
}

fn distance(grid: Grid, a: CoreId, b: CoreId) -> u32 {
    let ((ax, ay), (bx, by)) = (grid.pos(a), grid.pos(b));
    (ax.abs_diff(bx) + ay.abs_diff(by)) as u32
}

/// The annealer's state: who sits where, and what it costs.
struct State<'a> {
    p: &'a Problem,
    w: &'a Weights,
    pos: Vec<CoreId>,
    occupant: Vec<Option<usize>>,
    outward: Vec<usize>,
    /// Each core's column and row.
    xy: Vec<(u16, u16)>,
}

impl State<'_> {
    fn link_cost(&self, l: usize) -> f64 {
        let link = &self.p.links[l];
        let ((ax, ay), (bx, by)) = (self.xy[self.pos[link.a].0 as usize], self.xy[self.pos[link.b].0 as usize]);
        let extra = (ax.abs_diff(bx) + ay.abs_diff(by)).saturating_sub(1) as f64;
        if link.directed {
            extra * (self.w.words[l] + self.w.relay)
        } else {
            extra * PENALTY
        }
    }

    fn role_cost(&self, r: usize) -> f64 {
        self.p.devices[r].saturating_sub(self.outward[self.pos[r].0 as usize]) as f64 * PENALTY
    }

    /// The cost of everything roles `a` and `b` touch (each link once).
    fn local(&self, a: usize, b: Option<usize>) -> f64 {
        let mut c = self.role_cost(a) + self.p.by_role[a].iter().map(|&l| self.link_cost(l)).sum::<f64>();
        if let Some(b) = b {
            c += self.role_cost(b);
            // Links of `b` that `a` shares are counted once: they join `a` and `b`.
            c += self.p.by_role[b].iter().filter(|&&l| !self.p.links[l].joins(a, b)).map(|&l| self.link_cost(l)).sum::<f64>();
        }
        c
    }

    fn total(&self) -> f64 {
        (0..self.p.links.len()).map(|l| self.link_cost(l)).sum::<f64>() + (0..self.p.roles.len()).map(|r| self.role_cost(r)).sum::<f64>()
    }

    fn put(&mut self, r: usize, c: CoreId) {
        self.pos[r] = c;
        self.occupant[c.0 as usize] = Some(r);
    }

    fn found(&self) -> Found {
        let grid = self.p.grid;
        let broken_links = self.p.links.iter().filter(|l| !l.directed && distance(grid, self.pos[l.a], self.pos[l.b]) != 1).count();
        let broken_devices = (0..self.p.roles.len()).filter(|&r| self.role_cost(r) > 0.0).count();
        let min_relays =
            self.p.links.iter().filter(|l| l.directed).map(|l| distance(grid, self.pos[l.a], self.pos[l.b]).saturating_sub(1) as usize).sum();
        Found { cores: self.pos.clone(), proxy: self.total(), broken: broken_links + broken_devices, min_relays }
    }
}

/// The proxy cost of the placement `cores` (each role's core, as
/// [`Problem::roles`]) under `w`.
pub fn proxy(p: &Problem, w: &Weights, cores: &[CoreId]) -> f64 {
    let mut s = State::empty(p, w);
    for (r, &c) in cores.iter().enumerate() {
        s.put(r, c);
    }
    s.total()
}

impl<'a> State<'a> {
    /// No role placed yet.
    fn empty(p: &'a Problem, w: &'a Weights) -> State<'a> {
        let grid = p.grid;
        let outward = grid.ids().map(|c| Side::ALL.iter().filter(|&&s| grid.is_outward(c, s)).count()).collect();
        let xy = grid.ids().map(|c| grid.pos(c)).collect();
        State { p, w, pos: vec![CoreId(0); p.roles.len()], occupant: vec![None; grid.len()], outward, xy }
    }
}

/// A random start: pinned roles on their cores, then the free roles with the
/// fewest cores to choose from first, each on a random free core it may take.
fn start<'a>(p: &'a Problem, w: &'a Weights, rng: &mut XorShiftRng) -> Option<State<'a>> {
    let mut s = State::empty(p, w);
    for (r, c) in p.pinned.iter().enumerate() {
        if let Some(c) = *c {
            s.put(r, c);
        }
    }
    let mut free: Vec<usize> = p.free().collect();
    free.sort_by_key(|&r| p.allowed[r].len());
    for r in free {
        let open: Vec<CoreId> = p.allowed[r].iter().copied().filter(|c| s.occupant[c.0 as usize].is_none()).collect();
        if open.is_empty() {
            return None;
        }
        s.put(r, open[rng.random_range(0..open.len())]);
    }
    Some(s)
}

/// One restart: anneal from a random start, keep the cheapest state seen.
fn anneal_once(p: &Problem, w: &Weights, seed: u64, moves: u64, stop: Option<&AtomicBool>) -> Option<Found> {
    let mut rng = XorShiftRng::seed_from_u64(seed);
    let mut s = start(p, w, &mut rng)?;
    let free: Vec<usize> = p.free().collect();
    let mut cost = s.total();
    let mut best = s.found();
    if free.is_empty() {
        return Some(best);
    }
    let (t0, t1) = (4.0f64, 0.01f64);
    let cool = (t1 / t0).powf(1.0 / moves.max(1) as f64);
    let mut t = t0;
    for k in 0..moves {
        if k % 4096 == 0 && stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
            break;
        }
        t *= cool;
        let r = free[rng.random_range(0..free.len())];
        let cores = &p.allowed[r];
        let to = cores[rng.random_range(0..cores.len())];
        let from = s.pos[r];
        if to == from {
            continue;
        }
        let other = s.occupant[to.0 as usize];
        if let Some(o) = other {
            if p.pinned[o].is_some() || !p.may_take[o][from.0 as usize] {
                continue;
            }
        }
        let before = s.local(r, other);
        s.occupant[from.0 as usize] = None;
        s.put(r, to);
        if let Some(o) = other {
            s.put(o, from);
        }
        let delta = s.local(r, other) - before;
        if delta <= 0.0 || rng.random::<f64>() < (-delta / t).exp() {
            cost += delta;
            if cost < best.proxy - 1e-9 {
                best = s.found();
                cost = best.proxy;
            }
        } else {
            s.occupant[to.0 as usize] = other;
            s.put(r, from);
            if let Some(o) = other {
                s.put(o, to);
            }
        }
    }
    Some(best)
}

/// splitmix64: restart `k`'s seed from the search's seed.
fn restart_seed(seed: u64, k: usize) -> u64 {
    let mut z = seed.wrapping_add((k as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Run `a.restarts` searches on up to `threads` threads; their cheapest
/// states, fewest broken rules first, then cheapest, without repeats.
/// `None` when no start exists (the free roles do not fit the cores left).
/// Once `stop` is set, every search ends within a few thousand moves.
pub fn search(p: &Problem, w: &Weights, a: &Anneal, threads: usize, stop: Option<&AtomicBool>) -> Option<Vec<Found>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(vec![None; a.restarts]);
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, a.restarts.max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if k >= a.restarts {
                    break;
                }
                let f = anneal_once(p, w, restart_seed(a.seed, k), a.moves, stop);
                results.lock().unwrap_or_else(|e| e.into_inner())[k] = f;
            });
        }
    });
    let results: Vec<Option<Found>> = results.into_inner().unwrap_or_else(|e| e.into_inner());
    let mut found: Vec<Found> = results.into_iter().collect::<Option<Vec<_>>>()?;
    found.sort_by(|x, y| x.broken.cmp(&y.broken).then(x.proxy.total_cmp(&y.proxy)).then(x.cores.cmp(&y.cores)));
    found.dedup_by(|x, y| x.cores == y.cores);
    Some(found)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loaded::Folder;

    fn chain(n: usize) -> (Placement, Problem) {
        let mut roles = serde_json::Map::new();
        for i in 0..n {
            let mut ports = serde_json::Map::new();
            if i > 0 {
                ports.insert("in".into(), format!("r{:02}", i - 1).into());
            }
            if i + 1 < n {
                ports.insert("out".into(), format!("r{:02}", i + 1).into());
            }
            roles.insert(format!("r{i:02}"), serde_json::json!({ "program": "p.fs", "ports": ports }));
        }
        let text = serde_json::json!({ "version": 1, "roles": roles }).to_string();
        let p = Placement::parse("chain.json", &text).unwrap();
        let problem = p.problem("chain.json", &Folder { base: ".".into() });
        (p, problem.unwrap_or_else(|e| panic!("{e}")))
    }

    #[test]
    fn a_chain_of_free_roles_is_laid_out_between_neighbours() {
        let (_, p) = chain(36);
        let found = search(&p, &Weights::uniform(&p, 1.0), &Anneal { seed: 7, restarts: 4, moves: 200_000 }, 2, None).unwrap();
        assert_eq!(found[0].broken, 0, "{found:?}");
        assert_eq!(found[0].proxy, 0.0);
    }

    #[test]
    fn the_search_is_the_same_on_any_number_of_threads() {
        let (_, p) = chain(20);
        let a = Anneal { seed: 3, restarts: 5, moves: 20_000 };
        let w = Weights::uniform(&p, 1.0);
        assert_eq!(search(&p, &w, &a, 1, None), search(&p, &w, &a, 3, None));
    }

    #[test]
    fn more_roles_than_cores_are_refused() {
        let (mut more, _) = chain(40);
        more.set_key("chain.json", "roles.x", serde_json::json!({ "program": "p.fs" })).unwrap();
        let e = more.problem("chain.json", &Folder { base: ".".into() }).unwrap_err().to_string();
        assert!(e.contains("41 roles, but the chip has 40 cores"), "{e}");
    }
}

