//! Placement files: roles on cores, symbolic ports naming the role or device
//! at the other end, devices attached to roles; links between roles that are
//! not neighbours are routed through free cores running the relay program.
//!
//! ```json
//! { "version": 1, "profile": "s40c18",
//!   "roles": {
//!     "feed":   { "core": 0, "program": "../../programs/relay.fs",
//!                 "ports": { "in": "numbers", "out": { "to": "square" } } },
//!     "square": { "core": 9, "program": "../../programs/demo/square.fs",
//!                 "ports": { "in": { "from": "feed" }, "out": "sum" } } },
//!   "devices": {
//!     "numbers": { "kind": "source", "role": "feed", "words": [1, 2, 3] } } }
//! ```
//!
//! A port value is the peer's name, or `{ "to": peer }` / `{ "from": peer }`
//! when the link may need relays: a relay forwards one way, so a routed link
//! must say which way words go (on either end). Between neighbours the plain
//! name is enough. Program paths are relative to the placement file;
//! `relay-program` (default `../../programs/relay.fs`) is the relay.
//!
//! Routing: a breadth-first shortest path from writer to reader over cores
//! that hold no role and no earlier relay, neighbours tried in north, east,
//! south, west order, links routed in role-name then port-name order; so the
//! same file always gives the same relays. A device takes its role core's
//! first outward side (north, east, south, west) not used by a link, or the
//! `side` it names.
//!
//! On a board (`"board": "board.json"`, see [`crate::board`]) each role
//! names its `chip` (the board's first when it names none) and its core on
//! that chip; a link between roles on two chips is routed like any other,
//! its path crossing chips only over the board's SerDes links (a SerDes
//! link is one more neighbour of the two SerDes cores it joins), and the
//! placement runs the board's profile.

use crate::board::BoardSpec;
use crate::error::MapError;
use crate::loaded::{assemble_role, device_kind, key_err, DeviceFields, DeviceKindEntry, LinkInfo, LoadedRun, ProgramSource, Relative, Relay};
use s40_engine::{Board, ChipBuilder, ChipProfile, CoreId, DeviceSetup, Grid, Side};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, VecDeque};

/// A placement, parsed and typed: what a scenario configures before the
/// chip is built (constants, device streams and rates, overrides by key
/// path), so that no code edits JSON text. [`Placement::load`] routes its
/// links, assembles its programs and gives the [`LoadedRun`].
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Placement {
    version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    profile: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    step_limit: Option<u64>,
    #[serde(default = "default_relay")]
    relay_program: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    board: Option<String>,
    roles: BTreeMap<String, RoleEntry>,
    #[serde(default)]
    devices: BTreeMap<String, DeviceEntry>,
}


fn default_relay() -> String {
    "../../programs/relay.fs".into()
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct RoleEntry {
    /// The role's core; `None` for a free role, whose core `s40 place` chooses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    core: Option<u16>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    chip: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kind: Option<String>,
    program: String,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    ports: BTreeMap<String, PortSpec>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    constants: BTreeMap<String, i64>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
enum PortSpec {
    Peer(String),
    Directed(Directed),
}

impl PortSpec {
    /// The role or device at the other end, whichever way words go.
    fn peer(&self) -> Option<&str> {
        match self {
            PortSpec::Peer(p) => Some(p),
            PortSpec::Directed(Directed { to: Some(p), from: None }) | PortSpec::Directed(Directed { to: None, from: Some(p) }) => Some(p),
            PortSpec::Directed(_) => None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct Directed {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    to: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from: Option<String>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct DeviceEntry {
    role: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    side: Option<Side>,
    kind: DeviceKindEntry,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rate_bps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bits_per_word: Option<u32>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    words: Vec<i64>,
}

impl DeviceEntry {
    fn fields(&self) -> DeviceFields<'_> {
        DeviceFields { kind: self.kind, rate_bps: self.rate_bps, bits_per_word: self.bits_per_word, words: &self.words }
    }
}

impl Placement {
    /// Parse placement `file` (text `text`); errors name the key path.
    pub fn parse(file: &str, text: &str) -> Result<Placement, MapError> {
        crate::loaded::schema(file, text)
    }

    /// The profile it names (a built-in name or a file relative to it).
    pub fn profile_name(&self) -> &str {
        self.profile.as_deref().unwrap_or("s40c18")
    }

    /// The board file it names, if it is placed on a board.
    pub fn board_file(&self) -> Option<&str> {
        self.board.as_deref()
    }

    /// The chip `role` names (`None` for the board's first, or off a board).
    pub fn chip_of(&self, role: &str) -> Option<&str> {
        self.roles.get(role)?.chip.as_deref()
    }

    /// The core `role` is on; `None` when it is free (or not a role).
    pub fn core_of(&self, role: &str) -> Option<u16> {
        self.roles.get(role)?.core
    }

    /// Put `role` on `core` (no effect for a role the placement lacks).
    pub fn set_core(&mut self, role: &str, core: u16) {
        if let Some(r) = self.roles.get_mut(role) {
            r.core = Some(core);
        }
    }

    /// Free the roles `names` (all roles for `["all"]`): the search chooses
    /// their cores. Refused, naming it, for a role the placement lacks.
    pub fn free_roles(&mut self, file: &str, names: &[String]) -> Result<(), MapError> {
        if names.iter().any(|n| n == "all") {
            self.roles.values_mut().for_each(|r| r.core = None);
            return Ok(());
        }
        for n in names {
            let r = self.roles.get_mut(n).ok_or_else(|| key_err(file, format!("roles.{n}"), "no such role".into()))?;
            r.core = None;
        }
        Ok(())
    }

    /// The side device `name` names, if it names one.
    pub fn device_side(&self, name: &str) -> Option<Side> {
        self.devices.get(name)?.side
    }

    /// Rewrite every file path it holds (programs, the relay program, a
    /// profile file) with `f`, to write it into another folder.
    pub fn rebase(&mut self, f: &dyn Fn(&str) -> String) {
        for r in self.roles.values_mut() {
            r.program = f(&r.program);
        }
        self.relay_program = f(&self.relay_program);
        if let Some(b) = &mut self.board {
            *b = f(b);
        }
        if let Some(p) = self.profile.as_mut().filter(|p| !ChipProfile::builtin_names().any(|n| n == p.as_str())) {
            *p = f(p);
        }
    }

    /// Role names, in order.
    pub fn roles(&self) -> impl Iterator<Item = &str> {
        self.roles.keys().map(String::as_str)
    }

    /// The roles whose `kind` is `kind`, in name order.
    pub fn roles_of_kind<'a>(&'a self, kind: &'a str) -> impl Iterator<Item = &'a str> + 'a {
        self.roles.iter().filter(move |(_, r)| r.kind.as_deref() == Some(kind)).map(|(n, _)| n.as_str())
    }

    /// The role or device that `role`'s port `port` names, whether the link
    /// is plain or directed (and so however it is routed).
    pub fn peer(&self, role: &str, port: &str) -> Option<&str> {
        self.roles.get(role)?.ports.get(port)?.peer()
    }

    /// Whether device `name` is a source (`Some(true)`), a sink
    /// (`Some(false)`), or absent (`None`).
    pub fn device_is_source(&self, name: &str) -> Option<bool> {
        self.devices.get(name).map(|d| d.kind == DeviceKindEntry::Source)
    }

    /// Set constant `name` of `role`; refused (naming the key) for a role
    /// the placement does not have.
    pub fn set_constant(&mut self, file: &str, role: &str, name: &str, value: i64) -> Result<(), MapError> {
        let r = self.roles.get_mut(role).ok_or_else(|| key_err(file, format!("roles.{role}"), "no such role".into()))?;
        r.constants.insert(name.to_string(), value);
        Ok(())
    }

    /// Give source device `name` its words and, if any, its bit rate.
    pub fn set_source(&mut self, file: &str, name: &str, words: Vec<i64>, rate_bps: Option<f64>) -> Result<(), MapError> {
        let d = self.device_mut(file, name)?;
        d.words = words;
        if rate_bps.is_some() {
            d.rate_bps = rate_bps;
        }
        Ok(())
    }

    /// Set device `name`'s bit rate and bits per word.
    pub fn set_rate(&mut self, file: &str, name: &str, rate_bps: f64, bits_per_word: u32) -> Result<(), MapError> {
        let d = self.device_mut(file, name)?;
        d.rate_bps = Some(rate_bps);
        d.bits_per_word = Some(bits_per_word);
        Ok(())
    }

    fn device_mut(&mut self, file: &str, name: &str) -> Result<&mut DeviceEntry, MapError> {
        self.devices.get_mut(name).ok_or_else(|| key_err(file, format!("devices.{name}"), "no such device".into()))
    }

    /// Set the value at key path `path` (dots between keys, as errors name
    /// them: `roles.pe3.core`) and check the result against the schema.
    /// `file` names the placement in errors.
    pub fn set_key(&mut self, file: &str, path: &str, value: serde_json::Value) -> Result<(), MapError> {
        let mut v = serde_json::to_value(&*self).map_err(|e| key_err(file, path.to_string(), e.to_string()))?;
        let mut at = &mut v;
        for key in path.split('.') {
            at = match at {
                serde_json::Value::Object(o) => o.entry(key).or_insert(serde_json::Value::Null),
                _ => return Err(key_err(file, path.to_string(), format!("`{key}` is inside a value that is not an object"))),
            };
        }
        *at = value;
        *self = serde_path_to_error::deserialize(v).map_err(|e| key_err(file, e.path().to_string(), format!("{} (after setting `{path}`)", e.inner())))?;
        Ok(())
    }

    /// One placement for a board from copies of placements, each on some
    /// of its chips: part `p`'s copy of role or device `x` is `prefix/x`,
    /// and a role on the part's chip i (the first when it names none) goes
    /// on the board's chip `chips[i]`. `board` is the board file, relative
    /// to where the result's paths are. A part on a board of its own names
    /// its chips in `own`, in that board's order; a one-chip part gives none.
    pub fn on_board(file: &str, board: &str, parts: Vec<BoardPart>) -> Result<Placement, MapError> {
        let rename = |c: &str, x: &str| format!("{c}/{x}");
        let mut out = Placement {
            version: 1,
            profile: None,
            step_limit: None,
            relay_program: default_relay(),
            board: Some(board.to_string()),
            roles: BTreeMap::new(),
            devices: BTreeMap::new(),
        };
        for BoardPart { prefix, chips, own, placement: p } in parts {
            // Copies of one placement: its profile (checked against the board's when loaded).
            out.profile = out.profile.or(p.profile);
            out.step_limit = out.step_limit.max(p.step_limit);
            out.relay_program = p.relay_program;
            for (name, mut r) in p.roles {
                let i = match &r.chip {
                    None => 0,
                    Some(c) => own.iter().position(|o| o == c).ok_or_else(|| key_err(file, format!("roles.{name}.chip"), format!("the part's board has no chip `{c}`")))?,
                };
                let chip = chips.get(i).ok_or_else(|| key_err(file, format!("roles.{name}.chip"), format!("the part has {} chips on the board, this role is on its chip {}", chips.len(), i + 1)))?;
                r.chip = Some(chip.clone());
                for spec in r.ports.values_mut() {
                    match spec {
                        PortSpec::Peer(x) => *x = rename(&prefix, x),
                        PortSpec::Directed(d) => {
                            for x in [&mut d.to, &mut d.from].into_iter().flatten() {
                                *x = rename(&prefix, x);
                            }
                        }
                    }
                }
                out.roles.insert(rename(&prefix, &name), r);
            }
            for (name, mut d) in p.devices {
                d.role = rename(&prefix, &d.role);
                out.devices.insert(rename(&prefix, &name), d);
            }
        }
        Ok(out)
    }

    /// Route the links, attach the devices and assemble every role and relay
    /// for its position. Program paths are read through `files`, relative to
    /// the placement `file`.
    pub fn load(&self, file: &str, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
        load_parsed(file, self, files)
    }
}

/// A copy of a placement on some chips of a board ([`Placement::on_board`]).
#[derive(Clone, Debug)]
pub struct BoardPart {
    /// What its roles and devices are called: `prefix/role`.
    pub prefix: String,
    /// The board's chips it takes, in the order of its own.
    pub chips: Vec<String>,
    /// Its own chips' names, when it is on a board of its own.
    pub own: Vec<String>,
    /// The placement.
    pub placement: Placement,
}

/// Which way words go on a link, as one end declared it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dir {
    Any,
    Out,
    In,
}

/// One end of a role-to-role link.
#[derive(Clone, Debug)]
pub(crate) struct End {
    pub(crate) role: String,
    pub(crate) port: String,
    dir: Dir,
}

/// A refusal of where the roles sit ([`MapError::Placement`]).
fn place_err(file: &str, key: String, message: String) -> MapError {
    MapError::Placement(s40_engine::json::KeyError::new(file, key, message))
}

/// Shortest path from `a` to `b` whose inner cores are all free (every
/// core free: whether any path joins them).
fn route(grid: &Board, a: CoreId, b: CoreId, free: &[bool]) -> Option<Vec<CoreId>> {
    let mut prev: HashMap<CoreId, CoreId> = HashMap::new();
    let mut queue = VecDeque::from([a]);
    prev.insert(a, a);
    while let Some(c) = queue.pop_front() {
        for s in Side::ALL {
            let Some(n) = grid.neighbour(c, s) else { continue };
            if prev.contains_key(&n) {
                continue;
            }
            if n == b {
                let mut path = vec![b, c];
                let mut at = c;
                while at != a {
                    at = prev[&at];
                    path.push(at);
                }
                path.reverse();
                return Some(path);
            }
            if free[n.0 as usize] {
                prev.insert(n, c);
                queue.push_back(n);
            }
        }
    }
    None
}

/// Ports wired to devices: (role, port, device).
pub(crate) type DevicePorts = Vec<(String, String, String)>;

/// The links between roles (keyed by the name-ordered pair, with every end
/// that names the other) and the device ports, each end checked against
/// the other.
pub(crate) fn resolve_ports(file: &str, p: &Placement) -> Result<(Links, DevicePorts), MapError> {
    for name in p.roles.keys() {
        if p.devices.contains_key(name) {
            return Err(key_err(file, format!("roles.{name}"), format!("`{name}` names both a role and a device")));
        }
    }
    let mut links: BTreeMap<(String, String), Vec<End>> = BTreeMap::new();
    let mut device_ports: Vec<(String, String, String)> = vec![];
    for (name, r) in &p.roles {
        for (port, spec) in &r.ports {
            let key = format!("roles.{name}.ports.{port}");
            let (peer, dir) = match spec {
                PortSpec::Peer(peer) => (peer.clone(), Dir::Any),
                PortSpec::Directed(Directed { to: Some(t), from: None }) => (t.clone(), Dir::Out),
                PortSpec::Directed(Directed { to: None, from: Some(f) }) => (f.clone(), Dir::In),
                PortSpec::Directed(_) => {
                    return Err(key_err(file, key, "give exactly one of `to` and `from`".into()));
                }
            };
            if let Some(d) = p.devices.get(&peer) {
                if &d.role != name {
                    return Err(key_err(file, key, format!("device `{peer}` is attached to role `{}`, not `{name}`", d.role)));
                }
                device_ports.push((name.clone(), port.clone(), peer));
                continue;
            }
            if !p.roles.contains_key(&peer) {
                return Err(key_err(file, key, format!("unknown role or device `{peer}`")));
            }
            if &peer == name {
                return Err(key_err(file, key, "a role cannot link to itself".into()));
            }
            let pair = if *name < peer { (name.clone(), peer.clone()) } else { (peer.clone(), name.clone()) };
            links.entry(pair).or_default().push(End { role: name.clone(), port: port.clone(), dir });
        }
    }

    // Every link needs both ends to name each other.
    for ((a, b), ends) in &links {
        for (me, other) in [(a, b), (b, a)] {
            if !ends.iter().any(|e| &e.role == me) {
                let there = ends.iter().find(|e| &e.role == other).map(|e| e.port.clone()).unwrap_or_default();
                return Err(key_err(
                    file,
                    format!("roles.{me}.ports"),
                    format!("no port names `{other}`, but roles.{other}.ports.{there} names `{me}`"),
                ));
            }
        }
    }

    Ok((links, device_ports))
}

/// Role-to-role links by name-ordered pair: the ends that name each other.
pub(crate) type Links = BTreeMap<(String, String), Vec<End>>;

/// Which end of a link writes: `Some(role)` when an end says which way words
/// go, `None` for a plain link. Refused when both ends say they write.
pub(crate) fn writer_of<'a>(file: &str, a: &'a str, b: &'a str, ends: &[End]) -> Result<Option<&'a str>, MapError> {
    let writes = |role: &str| ends.iter().any(|e| (e.role == role && e.dir == Dir::Out) || (e.role != role && e.dir == Dir::In));
    match (writes(a), writes(b)) {
        (true, true) => {
            let e = &ends[0];
            Err(key_err(file, format!("roles.{}.ports.{}", e.role, e.port), format!("`{a}` and `{b}` both say they write this link")))
        }
        (true, false) => Ok(Some(a)),
        (false, true) => Ok(Some(b)),
        (false, false) => Ok(None),
    }
}

/// Parse a placement named `file` and build its chip; programs are read
/// through `files` relative to the placement.
pub fn load_placement(file: &str, text: &str, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    Placement::parse(file, text)?.load(file, files)
}

fn load_parsed(file: &str, p: &Placement, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    if p.version != 1 {
        return Err(key_err(file, "version".into(), format!("version {} is not supported (1 is)", p.version)));
    }
    let board = read_board(file, p, files)?;
    let profile = profile_of(file, p, board.as_ref(), files)?;
    let grid = &board.as_ref().map_or_else(|| Board::single(profile.grid), |b| b.board.clone());
    let mut layout = Layout::place_roles(file, p, board.as_ref(), profile.grid, grid)?;
    let (links, device_ports) = resolve_ports(file, p)?;
    layout.route_links(&links, board.as_ref().map_or("", |b| b.file.as_str()))?;
    let builder = layout.attach_devices(p, &device_ports, chip_builder(&profile, grid, p))?;
    layout.assemble(p, files, builder)
}

/// The board the placement names, read and parsed; `None` off a board.
fn read_board(file: &str, p: &Placement, files: &dyn ProgramSource) -> Result<Option<BoardSpec>, MapError> {
    let Some(b) = &p.board else { return Ok(None) };
    let text = files.read(b).map_err(|error| MapError::Read { file: file.to_string(), key: "board".into(), path: b.clone(), error })?;
    Ok(Some(BoardSpec::parse(b, &text, &Relative::to(files, b))?))
}

/// The profile the placement runs: on a board the board's (refused when
/// the placement names another), else the one it names.
fn profile_of(file: &str, p: &Placement, board: Option<&BoardSpec>, files: &dyn ProgramSource) -> Result<ChipProfile, MapError> {
    match (board, &p.profile) {
        (Some(b), None) => Ok(b.profile.clone()),
        (Some(b), Some(name)) => {
            if crate::loaded::load_profile(file, name, files)? != b.profile {
                return Err(key_err(
                    file,
                    "profile".into(),
                    format!("`{name}`: the placement is on board {}, whose chips run `{}`; a placement on a board runs its board's profile (leave `profile` out, or make the two agree)", b.file, b.profile.name),
                ));
            }
            Ok(b.profile.clone())
        }
        (None, _) => crate::loaded::load_profile(file, p.profile_name(), files),
    }
}

/// The index on the board of the chip role `name` names (0 when it names
/// none); refused for a chip the board lacks, or any chip when the
/// placement names no board.
fn chip_index(file: &str, name: &str, r: &RoleEntry, board: Option<&BoardSpec>) -> Result<usize, MapError> {
    match (&r.chip, board) {
        (None, _) => Ok(0),
        (Some(c), Some(b)) => b.chip(c).ok_or_else(|| {
            key_err(file, format!("roles.{name}.chip"), format!("board {} has no chip `{c}` (it has {})", b.file, b.board.chips.join(", ")))
        }),
        (Some(_), None) => Err(key_err(file, format!("roles.{name}.chip"), "the placement names no `board` to put the role on".into())),
    }
}

/// The chip's (or board's) builder for `profile`, with the placement's step limit.
fn chip_builder(profile: &ChipProfile, grid: &Board, p: &Placement) -> ChipBuilder {
    let mut builder = ChipBuilder::new(profile.clone());
    if grid.is_board() {
        builder = builder.board(grid.chips.clone(), &grid.links().collect::<Vec<_>>());
    }
    if let Some(limit) = p.step_limit {
        builder = builder.step_limit(limit);
    }
    builder
}

/// A placement being laid on the grid: where each role sits, which cores
/// are still free, what each core's sides carry, the ports' addresses, and
/// the relays and links routed so far.
struct Layout<'a> {
    /// The placement file, which errors name.
    file: &'a str,
    grid: &'a Board,
    core_of: BTreeMap<&'a str, CoreId>,
    /// Cores that hold no role and no relay, by board core id.
    free: Vec<bool>,
    /// Each role port's address, by (role, port).
    addr: BTreeMap<(String, String), u16>,
    /// What each side of a core carries, in words for errors.
    used: HashMap<(CoreId, Side), String>,
    relays: Vec<Relay>,
    /// Each relay's core and its input and output sides.
    relay_ports: Vec<(CoreId, Side, Side)>,
    links: Vec<LinkInfo>,
}

/// A role-to-role link with its writer and reader decided (for a plain
/// link, the name-ordered pair), as it is routed.
struct OrientedLink<'l> {
    writer: &'l String,
    reader: &'l String,
    /// The writer's and the reader's cores.
    wc: CoreId,
    rc: CoreId,
    /// Whether an end says which way words go, so relays may carry it.
    directed: bool,
    ends: &'l [End],
    writer_port: String,
    /// `writer.port -> reader.port` (`--` for a plain link).
    name: String,
    /// The writer's port key, which errors name.
    key: String,
}

impl<'a> Layout<'a> {
    /// Every role on its core (on its chip, on a board), nothing routed yet;
    /// refused for a role with no core, a core off the grid, a chip the
    /// board lacks, or a core another role has.
    fn place_roles(file: &'a str, p: &'a Placement, board: Option<&BoardSpec>, chip_grid: Grid, grid: &'a Board) -> Result<Layout<'a>, MapError> {
        let mut owner: Vec<Option<String>> = vec![None; grid.len()];
        let mut core_of: BTreeMap<&str, CoreId> = BTreeMap::new();
        for (name, r) in &p.roles {
            let Some(core) = r.core else {
                return Err(key_err(file, format!("roles.{name}.core"), "missing: give the role a core, or let `s40 place` choose one".into()));
            };
            if !chip_grid.contains(CoreId(core)) {
                return Err(key_err(file, format!("roles.{name}.core"), format!("core {core} is outside the {}-core grid", chip_grid.len())));
            }
            let id = grid.global(chip_index(file, name, r, board)?, CoreId(core));
            if let Some(other) = &owner[id.0 as usize] {
                return Err(key_err(file, format!("roles.{name}.core"), format!("core {} is already taken by role `{other}`", grid.name(id))));
            }
            owner[id.0 as usize] = Some(name.clone());
            core_of.insert(name, id);
        }
        Ok(Layout {
            file,
            grid,
            core_of,
            free: owner.iter().map(Option::is_none).collect(),
            addr: BTreeMap::new(),
            used: HashMap::new(),
            relays: vec![],
            relay_ports: vec![],
            links: vec![],
        })
    }

    /// Route every link, in role-name order: claim the sides its path
    /// uses, give its ports their addresses and put relays on its inner
    /// cores. `board_file` names the board in errors.
    fn route_links(&mut self, links: &Links, board_file: &str) -> Result<(), MapError> {
        for ((a, b), ends) in links {
            let link = self.orient(a, b, ends)?;
            let path = self.path(&link, board_file)?;
            self.claim_path(&link, &path)?;
            self.add_relays(&link, &path);
            self.links.push(LinkInfo { name: link.name, ends: (link.writer.clone(), link.reader.clone()), path });
        }
        Ok(())
    }

    /// The link between roles `a` and `b` (`ends` the ports naming each
    /// other), its writer and reader decided.
    fn orient<'l>(&self, a: &'l String, b: &'l String, ends: &'l [End]) -> Result<OrientedLink<'l>, MapError> {
        let (ca, cb) = (self.core_of[a.as_str()], self.core_of[b.as_str()]);
        let w = writer_of(self.file, a, b, ends)?;
        let (writer, reader) = if w == Some(b.as_str()) { (b, a) } else { (a, b) };
        let directed = w.is_some();
        let end_of = |role: &str| ends.iter().find(|e| e.role == role).map(|e| e.port.clone()).unwrap_or_default();
        let (wc, rc) = if writer == a { (ca, cb) } else { (cb, ca) };
        let name = format!("{writer}.{} {} {reader}.{}", end_of(writer), if directed { "->" } else { "--" }, end_of(reader));
        let key = format!("roles.{writer}.ports.{}", end_of(writer));
        Ok(OrientedLink { writer, reader, wc, rc, directed, ends, writer_port: end_of(writer), name, key })
    }

    /// The cores `link` passes, writer first: its two ends when they are
    /// neighbours, else the shortest path over free cores. Refused for
    /// chips no SerDes link of `board_file` joins, a plain link between
    /// cores that are not neighbours, or no free path.
    fn path(&self, link: &OrientedLink, board_file: &str) -> Result<Vec<CoreId>, MapError> {
        let (grid, file) = (self.grid, self.file);
        let (writer, reader, wc, rc) = (link.writer, link.reader, link.wc, link.rc);
        let (wn, rn) = (grid.name(wc), grid.name(rc));
        match grid.side_towards(wc, rc) {
            Some(_) => Ok(vec![wc, rc]),
            None if route(grid, wc, rc, &vec![true; grid.len()]).is_none() => {
                let (a, b) = (&grid.chips[grid.chip_of(wc)], &grid.chips[grid.chip_of(rc)]);
                Err(place_err(file, link.key.clone(), format!("`{writer}` (core {wn}) and `{reader}` (core {rn}) are on chips {a} and {b}, which no SerDes link of {board_file} joins")))
            }
            None if !link.directed => Err(place_err(
                file,
                link.key.clone(),
                format!("`{writer}` (core {wn}) and `{reader}` (core {rn}) are not neighbours; write {{\"to\": \"{reader}\"}} or {{\"from\": \"{writer}\"}} so relays can carry the link"),
            )),
            None => route(grid, wc, rc, &self.free).ok_or_else(|| {
                let serdes = if grid.is_board() { " (a SerDes core that relays one link is taken for any other)" } else { "" };
                place_err(file, link.key.clone(), format!("no free path from core {wn} to core {rn}: every route crosses a taken core{serdes}"))
            }),
        }
    }

    /// Claim the sides every step of `path` leaves and enters for `link`,
    /// and give the writer's ports the address of the first step's side,
    /// the reader's that of the last.
    fn claim_path(&mut self, link: &OrientedLink, path: &[CoreId]) -> Result<(), MapError> {
        let grid = self.grid;
        for (i, w) in path.windows(2).enumerate() {
            let out = grid.side_towards(w[0], w[1]).unwrap_or(Side::North);
            let back = grid.side_towards(w[1], w[0]).unwrap_or(Side::North);
            self.claim(w[0], out, format!("`{}`", link.name), link.key.clone())?;
            self.claim(w[1], back, format!("`{}`", link.name), link.key.clone())?;
            if i == 0 {
                for e in link.ends.iter().filter(|e| &e.role == link.writer) {
                    self.addr.insert((link.writer.to_string(), e.port.clone()), grid.port_of(w[0], out).addr());
                }
            }
            if i + 2 == path.len() {
                for e in link.ends.iter().filter(|e| &e.role == link.reader) {
                    self.addr.insert((link.reader.to_string(), e.port.clone()), grid.port_of(w[1], back).addr());
                }
            }
        }
        Ok(())
    }

    /// Book `core`'s `side` for `what`; refused (at `key`) when it already
    /// carries something.
    fn claim(&mut self, core: CoreId, side: Side, what: String, key: String) -> Result<(), MapError> {
        match self.used.insert((core, side), what.clone()) {
            Some(prev) => Err(place_err(self.file, key, format!("the {side} port of core {} carries both {prev} and {what}", self.grid.label(core)))),
            None => Ok(()),
        }
    }

    /// A relay of `link` on every inner core of `path`, which it takes.
    fn add_relays(&mut self, link: &OrientedLink, path: &[CoreId]) {
        for (k, &core) in path.iter().enumerate().skip(1).take(path.len().saturating_sub(2)) {
            self.free[core.0 as usize] = false;
            let input = self.grid.side_towards(core, path[k - 1]).unwrap_or(Side::North);
            let output = self.grid.side_towards(core, path[k + 1]).unwrap_or(Side::North);
            self.relays.push(Relay { core, role: format!("relay:{}.{}#{k}", link.writer, link.writer_port), link: link.name.clone() });
            self.relay_ports.push((core, input, output));
        }
    }

    /// Attach every device to `builder`, each on a side of its role's core
    /// ([`Layout::attach`]); refused for a device no port names.
    fn attach_devices(&mut self, p: &Placement, device_ports: &[(String, String, String)], mut builder: ChipBuilder) -> Result<ChipBuilder, MapError> {
        for (dname, d) in &p.devices {
            builder = builder.device(self.attach(dname, d, device_ports)?);
        }
        for (dname, d) in &p.devices {
            if !device_ports.iter().any(|(_, _, dev)| dev == dname) {
                return Err(key_err(self.file, format!("devices.{dname}"), format!("no port of role `{}` names this device", d.role)));
            }
        }
        Ok(builder)
    }

    /// Device `dname` on its role's core, an edge core, on the side it
    /// names or the first free outward one, which it claims; the role's
    /// ports that name it get that side's address.
    fn attach(&mut self, dname: &str, d: &DeviceEntry, device_ports: &[(String, String, String)]) -> Result<DeviceSetup, MapError> {
        let (file, grid) = (self.file, self.grid);
        let key = format!("devices.{dname}");
        let Some(&core) = self.core_of.get(d.role.as_str()) else {
            return Err(key_err(file, format!("{key}.role"), format!("unknown role `{}`", d.role)));
        };
        if !grid.is_edge(core) {
            return Err(place_err(file, key, format!("role `{}` sits on core {}, an inner core; devices attach to edge cores", d.role, grid.label(core))));
        }
        let side = match d.side {
            Some(s) => s,
            None => Side::ALL
                .into_iter()
                .find(|&s| grid.is_outward(core, s) && !self.used.contains_key(&(core, s)))
                .ok_or_else(|| place_err(file, key.clone(), format!("role `{}` sits on core {}, which has no free outward port", d.role, grid.label(core))))?,
        };
        if let Some(peer) = grid.serdes_peer(core, side) {
            return Err(place_err(file, format!("{key}.side"), format!("the {side} side of core {} carries the SerDes link to core {}", grid.label(core), grid.name(peer))));
        }
        if !grid.is_outward(core, side) {
            return Err(place_err(file, format!("{key}.side"), format!("the {side} side of core {} faces another core, not the outside", grid.label(core))));
        }
        self.claim(core, side, format!("device `{dname}`"), key.clone())?;
        for (r, port, _) in device_ports.iter().filter(|(_, _, dev)| dev == dname) {
            self.addr.insert((r.clone(), port.clone()), grid.port_of(core, side).addr());
        }
        let kind = device_kind(file, &key, d.fields())?;
        Ok(DeviceSetup { name: dname.to_string(), core, side, kind })
    }

    /// Assemble every role and relay for its position into `builder`: the
    /// loaded run. The roles' assembler errors are refused together, each once.
    fn assemble(self, p: &Placement, files: &dyn ProgramSource, mut builder: ChipBuilder) -> Result<LoadedRun, MapError> {
        let file = self.file;
        let mut roles = vec![];
        let mut errors = vec![];
        for (name, r) in &p.roles {
            let ports = r.ports.keys().filter_map(|port| self.addr.get(&(name.clone(), port.clone())).map(|&a| (port.clone(), a))).collect();
            match assemble_role(file, &format!("roles.{name}.program"), name, self.core_of[name.as_str()], &r.program, &r.constants, ports, files) {
                Ok((setup, info)) => {
                    builder = builder.core(setup);
                    roles.push(info);
                }
                Err(MapError::Asm(e)) => errors.extend(e.0),
                Err(e) => return Err(e),
            }
        }
        for (relay, &(core, input, output)) in self.relays.iter().zip(&self.relay_ports) {
            let ports = BTreeMap::from([("in".to_string(), self.grid.port_of(core, input).addr()), ("out".to_string(), self.grid.port_of(core, output).addr())]);
            let (setup, info) = assemble_role(file, "relay-program", &relay.role, core, &p.relay_program, &BTreeMap::new(), ports, files)?;
            builder = builder.core(setup);
            roles.push(info);
        }
        if !errors.is_empty() {
            // Roles sharing a program repeat its errors; report each once.
            let mut seen = std::collections::HashSet::new();
            errors.retain(|e| seen.insert(e.to_string()));
            return Err(MapError::Asm(s40_asm::AsmErrors(errors)));
        }
        roles.sort_by_key(|r| r.core);
        Ok(LoadedRun { file: file.to_string(), builder, roles, relays: self.relays, links: self.links })
    }
}

/// The placement as a map of the grid: role names in cells, relays as `~`;
/// on a board, a map for each chip under its name, then its SerDes links.
pub fn grid_map(profile: &ChipProfile, run: &LoadedRun) -> String {
    let board = run.builder.board_shape();
    if !board.is_board() {
        return chip_map(profile, run, 0);
    }
    let mut s = String::new();
    for (k, name) in board.chips.iter().enumerate() {
        s.push_str(&format!("chip {name}\n"));
        s.push_str(&chip_map(profile, run, k));
    }
    for (a, b) in board.links() {
        let carried = run.links.iter().filter(|l| l.path.windows(2).any(|w| (w[0], w[1]) == (a, b) || (w[0], w[1]) == (b, a))).count();
        s.push_str(&format!("SerDes {} - {}: {}\n", board.name(a), board.name(b), if carried == 0 { "unused".to_string() } else { format!("{carried} link(s)") }));
    }
    s
}

/// `role` without the `chip/` prefix of a copy on a board's chips.
fn unprefixed<'a>(board: &Board, role: &'a str) -> &'a str {
    match role.split_once('/') {
        Some((chip, rest)) if board.is_board() && board.chips.iter().any(|c| c == chip) => rest,
        _ => role,
    }
}

/// Chip `chip`'s map.
fn chip_map(profile: &ChipProfile, run: &LoadedRun, chip: usize) -> String {
    let grid = profile.grid;
    let board = run.builder.board_shape();
    let width = 12;
    let mut s = String::new();
    s.push_str("      ");
    for x in 0..grid.columns {
        s.push_str(&format!("{:<width$}", format!("x{x}")));
    }
    s.truncate(s.trim_end().len());
    s.push('\n');
    for y in (0..grid.rows).rev() {
        s.push_str(&format!("y{y:<4} "));
        for x in 0..grid.columns {
            let Some(local) = grid.at(x, y) else { continue };
            let id = board.global(chip, local);
            let cell = match run.roles.iter().find(|r| r.core == id) {
                Some(_) if run.relays.iter().any(|rel| rel.core == id) => format!("~{local}"),
                // A copy of a placement on a board's chips names its roles
                // `chip/role` (its first chip's name); the headings say the chips.
                Some(r) => unprefixed(board, &r.role).chars().take(width - 2).collect(),
                None => ".".into(),
            };
            s.push_str(&format!("{cell:<width$}"));
        }
        s.truncate(s.trim_end().len());
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_map_cuts_long_names_at_characters() {
        let run = LoadedRun {
            file: "p.json".into(),
            builder: ChipBuilder::new(ChipProfile::default_profile()),
            roles: vec![crate::RoleInfo { core: CoreId(0), role: "左カメラ入力左カメラ入力".into(), program: "p.fs".into(), words: 1 }],
            relays: vec![],
            links: vec![],
        };
        let map = grid_map(&ChipProfile::default_profile(), &run);
        assert!(map.contains("y0    左カメラ入力左カメラ  ."), "{map}");
    }

    #[test]
    fn route_avoids_taken_cores() {
        let g = Board::single(s40_engine::Grid { columns: 4, rows: 3 });
        let mut free = vec![true; 12];
        free[1] = false;
        let p = route(&g, CoreId(0), CoreId(2), &free).unwrap();
        assert_eq!(p, [CoreId(0), CoreId(4), CoreId(5), CoreId(6), CoreId(2)]);
        free[4] = false;
        assert_eq!(route(&g, CoreId(0), CoreId(2), &free), None);
    }
}
