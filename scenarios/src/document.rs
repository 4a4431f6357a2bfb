//! The run document (schema [`DOC_SCHEMA`]): what `s40 run --json` prints,
//! what `summary.json` holds, and what sweeps, `s40 regress` and `s40 place`
//! read, the same for every kind of run (README, "Run documents").
//!
//! One struct a part: [`RunDocument`] holds [`ChipTotals`], the figures
//! beside the paper's ([`FigureRow`]), the kind's [`Results`], a
//! [`CoreEntry`] per core, devices, a [`SinkEntry`] per sink and, on a
//! board, a [`ChipEntry`] per chip. Numbers are numbers and units are in the
//! key names. The JSON Schema of the document is derived from these types
//! ([`json_schema`]) and published as `scenarios/run-document.schema.json`;
//! a test checks the file is the types' and that every scenario's document
//! reads back into them unchanged.
//!
//! ```text
//!   Scenario::measure ─► DocParts ─► RunDocument::new ─► Measured.doc ─► --json, summary.json
//!                                                            └─► Metrics::of, Results::table ─► sweep and place rows
//! ```

use s40_engine::{ChipReport, CoreReport, DeviceReport, SimError, SinkLog};
use s40_reports::noc::{Counts, Distribution};
use s40_mapping::LoadedRun;
use s40_reports::FigureRow;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The schema of the run document. A change of its keys or their meaning
/// bumps the number.
pub const DOC_SCHEMA: &str = "s40-run/1";

/// A whole run, as one document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunDocument {
    /// `s40-run/1`.
    pub schema: String,
    /// The file run.
    pub file: String,
    /// Its title.
    pub title: String,
    /// `run`, `stereo` or `oa`.
    pub kind: String,
    /// `ok`, `deadlock`, `step-limit`, `trap`, `interrupted`, `error` or `mismatch`.
    pub status: String,
    /// The first line of the error, when the status is not `ok`.
    pub error: Option<String>,
    /// The chip's totals (a board's, all chips together).
    pub chip: ChipTotals,
    /// The table beside the paper's.
    pub figures: Vec<FigureRow>,
    /// The kind's results.
    pub results: Results,
    /// Per core, by id.
    pub cores: Vec<CoreEntry>,
    /// Per device.
    pub devices: Vec<DeviceReport>,
    /// What each sink got.
    pub sinks: Vec<SinkEntry>,
    /// Only on a board: each chip's totals.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub chips: Vec<ChipEntry>,
    /// Only when `--trace-max` cut a trace: the step each trace file stops at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace_cut_at_step: Option<BTreeMap<String, u64>>,
    /// Latency distributions: a stereo frame's pixels from camera to depth
    /// map; with a report, every link's words too.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<Latency>,
}

/// Latency distributions, in steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Latency {
    /// Stereo: each depth word from the first of its pixel's two camera
    /// words into the chip to the depth word out (per chip on a board).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel: Option<Distribution>,
    /// Per link (with a report): each word from its writer's arrival at the
    /// port to the transfer (0 when the reader was there first), SerDes
    /// wire time included; links with no word are left out.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<LinkLatency>,
    /// Steps left out at the start (`--warmup`): no word or pixel whose
    /// transfer starts (pixel: whose depth word leaves) before it counts.
    pub warmup_steps: u64,
}

/// One link's word latency.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkLatency {
    /// The writer: "core role" or "device NAME".
    pub writer: String,
    /// The reader.
    pub reader: String,
    /// Its words' latency.
    pub latency: Distribution,
}

impl Latency {
    /// The distribution of a stereo frame's pixels, `pixels` as (depth word
    /// out, latency) in ps, leaving out those out before `warmup_ps`.
    pub fn pixels(pixels: &[(u64, u64)], step_ps: u64, warmup_ps: u64) -> Option<Distribution> {
        let mut counts = Counts::new();
        for &(_, lat) in pixels.iter().filter(|(out, _)| *out >= warmup_ps) {
            s40_reports::noc::count(&mut counts, lat, step_ps);
        }
        Distribution::of(&counts)
    }
}

/// The chip's totals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChipTotals {
    /// The profile's name.
    pub profile: String,
    /// The reporting step, ps.
    pub step_ps: u64,
    /// The run's end in steps (rounded up).
    pub steps: u64,
    /// The run's end, ps.
    pub end_ps: u64,
    /// The run's end, seconds.
    pub seconds: f64,
    /// Opcodes retired.
    pub ops: u64,
    /// Words moved (core to core and with devices).
    pub words_moved: u64,
    /// Energy, joules.
    pub energy_j: f64,
    /// Average power, mW.
    pub power_mw: f64,
    /// Average power, % of the profile's maximum (of the chips' maxima together on a board).
    pub power_pct_of_max: f64,
    /// The event-stream fingerprint (hex).
    pub fingerprint: String,
    /// `direct`, `reference`, or why the reference engine ran.
    pub engine: String,
    /// Relay cores the mapper placed.
    pub relays: usize,
    /// The relays' share of the chip's energy, %.
    pub relay_tax_pct: f64,
}

/// What the kind of run found; each key only where the kind and the scene
/// give it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// Every output word equals the reference's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bit_exact: Option<bool>,
    /// Output words equal to the reference's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub words_exact: Option<u64>,
    /// Output words the reference gives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub words_expected: Option<u64>,
    /// Stereo with ground truth: bad pixels, % of all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bad_pct: Option<f64>,
    /// Stereo with a non-occlusion mask: bad pixels, % of the non-occluded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bad_nonocc_pct: Option<f64>,
    /// Stereo with ground truth: bad pixels, % of those a 3x3 window and D
    /// disparities decide (D <= x < W-1, 1 <= y < H-1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bad_decidable_pct: Option<f64>,
    /// Stereo with a mask: bad pixels, % of the decidable non-occluded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bad_nonocc_decidable_pct: Option<f64>,
    /// Stereo with a shared reference map: interior pixels that differ from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interior_px_differing: Option<u64>,
    /// Stereo with a shared reference map: interior pixels compared.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interior_px: Option<u64>,
    /// Obstacle avoidance: the UART words (48 tiles, top band first, then the winner counted from 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oa_values: Option<Vec<u32>>,
    /// Obstacle avoidance: the winner stripe, counted from 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oa_winner_stripe: Option<u64>,
    /// Obstacle avoidance: the winner's heading, a fraction of the field of view (negative: left).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oa_heading: Option<f64>,
    /// Obstacle avoidance with tiles: the host's winner ignoring the top band, counted from 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oa_lower_winner_stripe: Option<u64>,
    /// Obstacle avoidance with tiles: that winner's heading.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oa_lower_heading: Option<f64>,
    /// Stereo on a board whose parts take whole frames: the frames the run
    /// gave. The chip's totals are the run's; a frame's share of them is
    /// what the figures and [`crate::experiment::Metrics`] give.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<u64>,
}

impl Results {
    /// The numbers among [`Results::table`]'s columns, which a sweep's axis chart can show.
    pub const FIGURES: [&'static str; 6] = ["bad_pct", "bad_nonocc_pct", "bad_decidable_pct", "bad_nonocc_decidable_pct", "oa_winner_stripe", "oa_heading"];

    /// The results a sweep's or a placement search's table shows, by column name.
    pub fn table(&self) -> BTreeMap<String, serde_json::Value> {
        let mut t = BTreeMap::new();
        let mut put = |k: &str, v: Option<serde_json::Value>| {
            if let Some(v) = v {
                t.insert(k.to_string(), v);
            }
        };
        put("bit_exact", self.bit_exact.map(Into::into));
        put("bad_pct", self.bad_pct.map(Into::into));
        put("bad_nonocc_pct", self.bad_nonocc_pct.map(Into::into));
        put("bad_decidable_pct", self.bad_decidable_pct.map(Into::into));
        put("bad_nonocc_decidable_pct", self.bad_nonocc_decidable_pct.map(Into::into));
        put("oa_winner_stripe", self.oa_winner_stripe.map(Into::into));
        put("oa_heading", self.oa_heading.map(Into::into));
        t
    }
}

/// One core: the engine's counters and what the mapping put there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CoreEntry {
    /// The engine's counters (on a board `id` is the board's: chip k's core i is 40k + i).
    #[serde(flatten)]
    pub counters: CoreReport,
    /// The program file, when the core has one.
    pub program: Option<String>,
    /// Words of RAM the program takes.
    pub program_words: Option<usize>,
    /// The mapper placed a relay here.
    pub relay: bool,
    /// Average power, mW.
    pub power_mw: f64,
    /// Only on a board: the core's chip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chip: Option<String>,
    /// Only on a board: the core's number on its chip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chip_core: Option<u16>,
    /// The compass side (`east`, ...) of each of the chip's port names for this core.
    pub port_sides: BTreeMap<String, String>,
}

/// What one sink got.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SinkEntry {
    /// The device's name.
    pub name: String,
    /// The words, in arrival order.
    pub words: Vec<u32>,
    /// When each arrived, ps.
    pub times_ps: Vec<u64>,
}

/// One chip of a board.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChipEntry {
    /// The chip's name in the board file.
    pub name: Option<String>,
    /// Opcodes retired.
    pub ops: u64,
    /// Words moved.
    pub words_moved: u64,
    /// Energy, joules.
    pub energy_j: f64,
    /// Average power, mW.
    pub power_mw: f64,
    /// Average power, % of one chip's maximum.
    pub power_pct_of_max: f64,
    /// Words written over SerDes links.
    pub serdes_words: u64,
    /// Cores with a program.
    pub cores_programmed: usize,
}

/// A run's status for tables and documents, and its one-line error:
/// `ok`, `deadlock`, `step-limit`, `trap`, `interrupted`, `error`, `mismatch`.
pub fn status_of(stop: Option<&SimError>, mismatch: Option<&str>) -> (&'static str, Option<String>) {
    match (stop, mismatch) {
        (Some(SimError::Deadlock(d)), _) => ("deadlock", Some(d.to_string())),
        (Some(e @ SimError::StepLimit { .. }), _) => ("step-limit", Some(e.to_string())),
        (Some(e @ SimError::Trap { .. }), _) => ("trap", Some(e.to_string())),
        (Some(e @ SimError::Interrupted { .. }), _) => ("interrupted", Some(e.to_string())),
        (Some(e), _) => ("error", Some(e.to_string())),
        (None, Some(why)) => ("mismatch", Some(why.to_string())),
        (None, None) => ("ok", None),
    }
}

/// What a run document is made of.
#[derive(Debug)]
pub struct DocParts<'a> {
    /// The file run.
    pub file: &'a str,
    /// Its title.
    pub title: &'a str,
    /// `run`, `stereo` or `oa`.
    pub kind: &'a str,
    /// The chip it ran on.
    pub chip: &'a LoadedRun,
    /// The counters.
    pub report: &'a ChipReport,
    /// How it stopped early, if it did.
    pub stop: Option<&'a SimError>,
    /// Why the output is wrong, if it is.
    pub mismatch: Option<&'a str>,
    /// The figures beside the paper's.
    pub figures: &'a [FigureRow],
    /// The kind's results.
    pub results: Results,
    /// What the sinks got.
    pub sinks: &'a [SinkLog],
    /// Each chip's counters (one for a lone chip, which the document leaves out).
    pub chips: &'a [ChipReport],
}

impl RunDocument {
    /// The document of a run.
    pub fn new(d: DocParts<'_>) -> RunDocument {
        let r = d.report;
        let (status, error) = status_of(d.stop, d.mismatch);
        RunDocument {
            schema: DOC_SCHEMA.to_string(),
            file: d.file.to_string(),
            title: d.title.to_string(),
            kind: d.kind.to_string(),
            status: status.to_string(),
            error: error.map(|e| e.lines().next().unwrap_or_default().to_string()),
            chip: ChipTotals {
                profile: r.profile.clone(),
                step_ps: r.step_ps,
                steps: r.steps,
                end_ps: r.end_ps,
                seconds: r.seconds,
                ops: r.ops,
                words_moved: r.transfers,
                energy_j: r.energy_j,
                power_mw: r.power_mw,
                power_pct_of_max: r.power_pct_of_max,
                fingerprint: r.fingerprint.clone(),
                engine: r.engine.clone(),
                relays: d.chip.relays.len(),
                relay_tax_pct: relay_tax_pct(d.chip, r),
            },
            figures: d.figures.to_vec(),
            results: d.results,
            cores: cores(d.chip, r),
            devices: r.devices.clone(),
            sinks: d
                .sinks
                .iter()
                .map(|s| SinkEntry { name: s.name.clone(), words: s.words.iter().map(|(_, w)| w.get()).collect(), times_ps: s.words.iter().map(|(t, _)| t.0).collect() })
                .collect(),
            chips: match d.chips.len() {
                0 | 1 => vec![],
                _ => d.chips.iter().map(chip_entry).collect(),
            },
            trace_cut_at_step: None,
            latency: None,
        }
    }

    /// The document as JSON text, pretty, with a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }
}

/// The relays' share of the chip's energy, %.
fn relay_tax_pct(chip: &LoadedRun, r: &ChipReport) -> f64 {
    // Plus 0: an empty sum of floats is -0.
    let relay_j: f64 = chip.relays.iter().map(|x| r.cores[x.core.0 as usize].energy_j).sum::<f64>() + 0.0;
    if r.energy_j > 0.0 {
        relay_j / r.energy_j * 100.0
    } else {
        0.0
    }
}

fn cores(chip: &LoadedRun, r: &ChipReport) -> Vec<CoreEntry> {
    let secs = r.seconds.max(1e-18);
    let board = chip.builder.board_shape();
    r.cores
        .iter()
        .map(|c| {
            let role = chip.roles.iter().find(|x| x.core == c.id);
            CoreEntry {
                counters: c.clone(),
                program: role.map(|x| x.program.clone()),
                program_words: role.map(|x| x.words),
                relay: chip.relays.iter().any(|x| x.core == c.id),
                power_mw: c.energy_j / secs * 1e3,
                chip: board.is_board().then(|| board.chips[board.chip_of(c.id)].clone()),
                chip_core: board.is_board().then(|| board.local(c.id).0),
                port_sides: s40_isa::Port::ALL.iter().map(|&p| (p.name().to_string(), board.side_of(c.id, p).name().to_string())).collect(),
            }
        })
        .collect()
}

fn chip_entry(c: &ChipReport) -> ChipEntry {
    ChipEntry {
        name: c.chip.clone(),
        ops: c.ops,
        words_moved: c.transfers,
        energy_j: c.energy_j,
        power_mw: c.power_mw,
        power_pct_of_max: c.power_pct_of_max,
        serdes_words: c.serdes_words,
        cores_programmed: c.cores.iter().filter(|x| x.role.is_some()).count(),
    }
}

/// The JSON Schema of [`RunDocument`], as `scenarios/run-document.schema.json` holds it.
pub fn json_schema() -> String {
    serde_json::to_string_pretty(&schemars::schema_for!(RunDocument)).unwrap_or_default() + "\n"
}
