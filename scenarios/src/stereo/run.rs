//! Running a frame: the chip built and run, the depth map taken from the sink and compared with the reference, a split frame's parts stitched.

use super::{SplitKind, StereoResult, StereoScenario};
use crate::error::ScenarioError;
use crate::gray::Gray;
use crate::reference::{self, Cost};
use s40_engine::{Finished, NoObserver, Observer, SimError, Simulation};
use s40_mapping::ProgramSource;

impl StereoScenario {
    /// The chip, built and checked. A caller that writes output builds first
    /// (so bad settings are refused before anything is written) and runs it
    /// with [`StereoScenario::run_on`].
    pub fn build(&self) -> Result<Simulation, ScenarioError> {
        Ok(self.run.build()?)
    }

    /// Build the chip and run one frame.
    pub fn run<O: Observer>(&self, obs: &mut O) -> Result<StereoResult, ScenarioError> {
        Ok(self.run_on(self.build()?, obs))
    }

    /// Run one frame on `sim`, a chip from [`StereoScenario::build`].
    pub fn run_on<O: Observer>(&self, mut sim: Simulation, obs: &mut O) -> StereoResult {
        let result = sim.run(obs);
        self.result_of(&sim, result)
    }

    /// What the frame that ended with `result` on `sim` gave, against the reference.
    pub fn result_of(&self, sim: &Simulation, result: Result<Finished, SimError>) -> StereoResult {
        let report = sim.report();
        let chips = sim.chip_reports();
        let (w, h) = (self.left.width, self.left.height);
        let sink = if self.oa.is_some() { "uart" } else { "depth" };
        let (sinks, stop) = match result {
            Ok(f) => (f.sinks, None),
            Err(e) => (vec![], Some(e)),
        };
        let words_of = |name: &str| -> Vec<u32> { sinks.iter().find(|s| s.name == name).map(|s| s.words.iter().map(|(_, w)| w.get()).collect()).unwrap_or_default() };
        if !self.parts.is_empty() {
            let mut depth = Gray::new(w, h);
            let (mut mismatches, mut outputs, mut expected) = (0, 0, 0);
            let mut part_done_ps = vec![];
            let whole_frames = self.split == Some(SplitKind::Frames);
            // Parts of whole frames share the one reference, and the depth
            // map is the first part's.
            let shared = whole_frames.then(|| reference::stream(&self.left, &self.right, self.cost, self.disparities));
            for (k, part) in self.parts.iter().enumerate() {
                let name = format!("{}/depth", part.chip);
                part_done_ps.push(sinks.iter().find(|s| s.name == name).and_then(|s| s.words.last()).map_or(0, |(t, _)| t.0));
                let words = words_of(&name);
                let own;
                let expect: &[u8] = match &shared {
                    Some(e) => e,
                    None => {
                        own = reference::stream(&part.left, &part.right, self.cost, self.disparities);
                        &own
                    }
                };
                mismatches += expect.iter().zip(&words).filter(|(a, b)| **a as u32 != **b).count() + expect.len().abs_diff(words.len());
                outputs += words.len();
                expected += expect.len();
                if whole_frames && k > 0 {
                    continue;
                }
                let (vw, vh) = (part.view.x1 - part.view.x0, part.view.y1 - part.view.y0);
                let got = reference::depth(&words.iter().map(|&v| v as u8).collect::<Vec<_>>(), vw, vh);
                for y in part.out.y0..part.out.y1 {
                    for x in part.out.x0..part.out.x1 {
                        depth.pixels[y * w + x] = got.at(x - part.view.x0, y - part.view.y0);
                    }
                }
            }
            // Parts of whole frames are each checked against the whole
            // frame's reference above: there is nothing stitched.
            let whole_frame = (stop.is_none() && !whole_frames).then(|| {
                let whole = reference::depth(&reference::stream(&self.left, &self.right, self.cost, self.disparities), w, h);
                let differ: Vec<usize> = (0..w * h).filter(|&i| whole.pixels[i] != depth.pixels[i]).collect();
                let border = differ.iter().filter(|&&i| i % w < self.disparities || i % w == w - 1).count();
                (differ.len(), border, w * h)
            });
            let one_chip_steps = self.baseline_steps(sim, stop.is_some());
            // A run that stopped early gave no whole frames to share its figures.
            let frames = if whole_frames && stop.is_none() { self.parts.len() } else { 1 };
            return StereoResult { report, depth, mismatches, outputs, stop, oa_values: None, expected, chips, whole_frame, one_chip_steps, part_done_ps, frames };
        }
        let words = words_of(sink);
        let expect = reference::stream(&self.left, &self.right, self.cost, self.disparities);
        let expect: Vec<u32> = match self.oa {
            Some(oa) => reference::obstacle_values(&expect, w, h, oa.near, oa.tiles),
            None => expect.iter().map(|&d| d as u32).collect(),
        };
        let mismatches = expect.iter().zip(&words).filter(|(a, b)| a != b).count() + expect.len().abs_diff(words.len());
        let (depth, oa_values) = match self.oa {
            Some(_) => (Gray::new(w, h), Some(words.clone())),
            None => (reference::depth(&words.iter().map(|&v| v as u8).collect::<Vec<_>>(), w, h), None),
        };
        StereoResult { report, depth, mismatches, outputs: words.len(), stop, oa_values, expected: expect.len(), chips, whole_frame: None, one_chip_steps: None, part_done_ps: vec![], frames: 1 }
    }

    /// Run one frame without observing events.
    pub fn run_plain(&self) -> Result<StereoResult, ScenarioError> {
        self.run(&mut NoObserver)
    }
}

/// Steps of one cost sequence on a PE, measured by running the PE program's
/// `cost` word on a core: the fewest and most over both signs of L − R, plus
/// the 6 steps around each call in the column loop (`@+ inv + .`, `call`,
/// and the `+` into the column sum). The paper's counts are 19 (absolute) and
/// 56 (squared).
pub fn cost_steps(cost: Cost, files: &dyn ProgramSource) -> Option<(u64, u64)> {
    let src = files.read("../../programs/stereo/pe.fs").ok()?;
    let mut syms = s40_asm::Symbols::default();
    for (k, v) in [("j", 0), ("sq", cost.pe_constant()), ("fwd", 1), ("wta", 0)] {
        syms.constants.insert(k.into(), v);
    }
    for p in ["rin", "lin", "succ"] {
        syms.ports.insert(p.into(), s40_isa::Port::Right.addr());
    }
    let prog = s40_asm::assemble("pe.fs", &src, &syms).ok()?;
    let entry = *prog.labels.get("cost")?;
    let costs = s40_core::CostTable::from_classes([s40_core::Picos(1); 4], [s40_core::Femtojoules(0); 4]);
    let steps = |x: i64| {
        // T = x = L + ~R; the return address (R's reset value) points into I/O
        // space, so the core stops at the fetch after `;`.
        let mut image = prog.image();
        let start = image.len();
        image.push(s40_isa::Bundle::new(&[s40_isa::Opcode::FetchP, s40_isa::Opcode::Jump], entry as u32).ok()?.emit());
        image.push(s40_isa::Word::from_i64(x)?);
        let mut core = s40_core::Core::with_program(&image, start as u16);
        core.set_costs(&costs);
        let mut now = s40_core::Picos(0);
        let mut counts = [0u64; 32];
        let _ = core.run(&mut now, s40_core::Picos(10_000), &mut counts);
        Some(counts.iter().sum::<u64>() - 2 + 6)
    };
    let (a, b) = (steps(-10)?, steps(10)?);
    Some((a.min(b), a.max(b)))
}
