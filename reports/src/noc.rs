//! Statistics a network-on-chip user expects: latency distributions (each
//! link's words from the writer's arrival to the transfer; a frame's pixels
//! from camera to depth map) and time series of each core's activity and
//! each link's words in fixed windows.
//!
//! [`NocStats`] is an observer that takes events in any order (each core's
//! own events come in its time order from either engine, and everything it
//! keeps adds up whatever the order across cores), so it runs beside the
//! direct engine. Latencies are kept exactly, as counts per whole step, and
//! [`Distribution`] summarises them: count, mean, min, percentiles, max and
//! a histogram. A warm-up (`warmup`) leaves out every word whose transfer
//! starts before it, and every window that starts before it.

use s40_core::PortRequest;
use s40_engine::{Endpoint, Observer, Picos, SimEvent};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A latency distribution, in steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Distribution {
    /// Samples.
    pub count: u64,
    /// Mean, steps.
    pub mean: f64,
    /// Least, steps.
    pub min: u64,
    /// Median, steps (the least value at or above half the samples).
    pub p50: u64,
    /// 90th percentile, steps.
    pub p90: u64,
    /// 99th percentile, steps.
    pub p99: u64,
    /// Greatest, steps.
    pub max: u64,
    /// Up to 40 equal bins from `min` to `max`: (from, to (not included), samples).
    pub histogram: Vec<(u64, u64, u64)>,
}

impl Distribution {
    /// The distribution of `counts` (value in steps to samples); `None` when empty.
    pub fn of(counts: &BTreeMap<u64, u64>) -> Option<Distribution> {
        let count: u64 = counts.values().sum();
        let (&min, &max) = (counts.keys().next()?, counts.keys().next_back()?);
        let at = |q: f64| -> u64 {
            let want = ((count as f64 * q).ceil() as u64).clamp(1, count);
            let mut seen = 0;
            counts.iter().find(|(_, n)| {
                seen += **n;
                seen >= want
            }).map_or(max, |(v, _)| *v)
        };
        let sum: u128 = counts.iter().map(|(v, n)| u128::from(*v) * u128::from(*n)).sum();
        let width = (max - min) / 40 + 1;
        let mut histogram: Vec<(u64, u64, u64)> = (0..=(max - min) / width).map(|k| (min + k * width, min + (k + 1) * width, 0)).collect();
        for (v, n) in counts {
            histogram[((v - min) / width) as usize].2 += n;
        }
        Some(Distribution { count, mean: sum as f64 / count as f64, min, p50: at(0.5), p90: at(0.9), p99: at(0.99), max, histogram })
    }
}

/// Values in steps to samples.
pub type Counts = BTreeMap<u64, u64>;

/// Add `ps` (as whole steps, rounded down) to `counts`.
pub fn count(counts: &mut Counts, ps: u64, step_ps: u64) {
    *counts.entry(ps / step_ps.max(1)).or_default() += 1;
}

/// A link as the events name it: the writer and the reader.
pub type LinkEnds = (Endpoint, Endpoint);

/// What [`NocStats`] gathered.
#[derive(Clone, Debug, Default)]
pub struct NocRecord {
    /// Per link: the latency of each word, from the writer's arrival at the
    /// port (a write that found its reader waiting: the reader's arrival,
    /// 0) to the transfer, in steps.
    pub links: BTreeMap<LinkEnds, Counts>,
    /// With windows: the window width, ps, per core its busy ps in each
    /// window, and per link its words in each window.
    pub series: Option<Series>,
}

/// Most windows a time series keeps (a CSV row a core or a link each):
/// past them the series stops, and says so ([`Series::of_windows`]).
pub const MAX_WINDOWS: usize = 10_000;

/// Time series in fixed windows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Window width, ps.
    pub window_ps: u64,
    /// Windows kept: up to the run's end, at most [`MAX_WINDOWS`].
    pub windows: usize,
    /// Windows the whole run spans (more than `windows` when the series stopped at the limit).
    pub of_windows: usize,
    /// The first window after the warm-up: those before it are left out.
    pub first: usize,
    /// Per core, its suspended ps in each window.
    pub suspended: Vec<Vec<u64>>,
    /// Per link, its words in each window.
    pub words: BTreeMap<LinkEnds, Vec<u64>>,
}

impl Series {
    /// Core `c`'s share of window `k` executing, 0..1 (`end`: the run's end, ps).
    pub fn activity(&self, c: usize, k: usize, end: u64) -> f64 {
        let (a, b) = (k as u64 * self.window_ps, ((k as u64 + 1) * self.window_ps).min(end));
        let span = b.saturating_sub(a).max(1);
        let s = self.suspended.get(c).and_then(|v| v.get(k)).copied().unwrap_or(0);
        1.0 - (s as f64 / span as f64).min(1.0)
    }
}

/// Latencies below this many steps are counted in a flat table.
const DENSE: usize = 4096;

/// One link's latency counts as they are gathered: a flat table for the
/// common small values, a map for the rest.
#[derive(Clone, Debug)]
struct Gathering {
    ends: LinkEnds,
    dense: Vec<u64>,
    rest: Counts,
    /// With windows: words in each window.
    words: Vec<u64>,
}

/// Gathers link latencies and, with a window, time series.
#[derive(Clone, Debug)]
pub struct NocStats {
    step_ps: u64,
    warmup: Picos,
    /// Each core's write arrival, while it waits to write.
    writing: Vec<Option<Picos>>,
    /// Each core's suspension start, while suspended.
    since: Vec<Option<Picos>>,
    links: Vec<Gathering>,
    index: std::collections::HashMap<LinkEnds, usize>,
    /// Per writer (a core, or a device after the cores), the link it wrote last.
    last: Vec<Option<usize>>,
    record: NocRecord,
}

impl NocStats {
    /// Statistics of `cores` cores at `step_ps` a step; `window` (ps) adds
    /// time series; nothing before `warmup` counts.
    pub fn new(cores: usize, step_ps: u64, window: Option<Picos>, warmup: Picos) -> NocStats {
        let series = window.map(|w| Series { window_ps: w.0.max(1), windows: 0, of_windows: 0, first: 0, suspended: vec![vec![]; cores], words: BTreeMap::new() });
        NocStats {
            step_ps,
            warmup,
            writing: vec![None; cores],
            since: vec![None; cores],
            links: vec![],
            index: Default::default(),
            last: vec![],
            record: NocRecord { links: BTreeMap::new(), series },
        }
    }

    /// The index of link `ends` in `links`, made on first sight.
    fn link(&mut self, ends: LinkEnds) -> usize {
        let writer = match ends.0 {
            Endpoint::Core(c, _) => c.0 as usize,
            Endpoint::Device(d) => self.since.len() + d,
        };
        if let Some(k) = self.last.get(writer).copied().flatten().filter(|&k| self.links[k].ends == ends) {
            return k;
        }
        let next = self.links.len();
        let k = *self.index.entry(ends).or_insert(next);
        if k == next {
            self.links.push(Gathering { ends, dense: vec![0; DENSE], rest: Counts::new(), words: vec![] });
        }
        if self.last.len() <= writer {
            self.last.resize(writer + 1, None);
        }
        self.last[writer] = Some(k);
        k
    }

    /// Close every open suspension at `end` and give what was gathered.
    pub fn finish(mut self, end: Picos) -> NocRecord {
        for g in std::mem::take(&mut self.links) {
            let mut counts = g.rest;
            counts.extend(g.dense.iter().enumerate().filter(|(_, n)| **n > 0).map(|(v, n)| (v as u64, *n)));
            self.record.links.insert(g.ends, counts);
            if let Some(s) = &mut self.record.series {
                s.words.insert(g.ends, g.words);
            }
        }
        for c in 0..self.since.len() {
            if let Some(s) = self.since[c].take() {
                self.suspended(c, s, end.max(s));
            }
        }
        if let Some(s) = &mut self.record.series {
            s.of_windows = end.0.div_ceil(s.window_ps).max(1) as usize;
            s.windows = s.of_windows.min(MAX_WINDOWS);
            for v in s.suspended.iter_mut().chain(s.words.values_mut()) {
                v.resize(s.windows, 0);
            }
            s.first = (self.warmup.0.div_ceil(s.window_ps) as usize).min(s.windows);
        }
        self.record
    }

    /// Core `c` suspended over `[a, b)`: added to the windows it spans.
    fn suspended(&mut self, c: usize, mut a: Picos, b: Picos) {
        let Some(s) = &mut self.record.series else { return };
        let Some(bins) = s.suspended.get_mut(c) else { return };
        while a < b {
            let k = (a.0 / s.window_ps) as usize;
            if k >= MAX_WINDOWS {
                break;
            }
            let end = Picos(((k as u64 + 1) * s.window_ps).min(b.0));
            if bins.len() <= k {
                bins.resize(k + 1, 0);
            }
            bins[k] += (end - a).0;
            a = end;
        }
    }
}

impl Observer for NocStats {
    fn any_order(&self) -> bool {
        true
    }

    fn restart(&mut self) {
        let window = self.record.series.as_ref().map(|s| Picos(s.window_ps));
        *self = NocStats::new(self.since.len(), self.step_ps, window, self.warmup);
    }

    fn on_event(&mut self, event: &SimEvent) {
        match *event {
            SimEvent::Suspend { time, core, request } => {
                let c = core.0 as usize;
                if let Some(s) = self.since.get_mut(c) {
                    *s = Some(time);
                }
                if let (PortRequest::Write { .. }, Some(w)) = (request, self.writing.get_mut(c)) {
                    *w = Some(time);
                }
            }
            SimEvent::Transfer { start, from, to, .. } => {
                for e in [from, to] {
                    if let Endpoint::Core(c, _) = e {
                        if let Some(s) = self.since.get_mut(c.0 as usize).and_then(Option::take) {
                            self.suspended(c.0 as usize, s, start.max(s));
                        }
                    }
                }
                let arrived = match from {
                    Endpoint::Core(c, _) => self.writing.get_mut(c.0 as usize).and_then(Option::take).unwrap_or(start),
                    Endpoint::Device(_) => start,
                };
                if start < self.warmup {
                    return;
                }
                let k = self.link((from, to));
                let steps = (start - arrived.min(start)).0 / self.step_ps.max(1);
                let g = &mut self.links[k];
                match g.dense.get_mut(steps as usize) {
                    Some(n) => *n += 1,
                    None => *g.rest.entry(steps).or_default() += 1,
                }
                if let Some(s) = &self.record.series {
                    let w = (start.0 / s.window_ps) as usize;
                    if w < MAX_WINDOWS {
                        if g.words.len() <= w {
                            g.words.resize(w + 1, 0);
                        }
                        g.words[w] += 1;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use s40_core::ReadKind;
    use s40_engine::CoreId;
    use s40_isa::{Port, PortSet, Word};

    /// A window of 1 ps over a long run keeps the first windows and says how many the run spans.
    #[test]
    fn a_series_stops_at_its_limit() {
        let mut n = NocStats::new(1, 1, Some(Picos(1)), Picos::ZERO);
        n.on_event(&SimEvent::Suspend { time: Picos(0), core: CoreId(0), request: PortRequest::IoRead });
        let s = n.finish(Picos(50_000_000)).series.unwrap();
        assert_eq!((s.windows, s.of_windows), (MAX_WINDOWS, 50_000_000));
        assert_eq!(s.suspended[0].len(), MAX_WINDOWS);
    }

    #[test]
    fn percentiles_and_histogram() {
        let counts: Counts = (1..=100).map(|v| (v, 1)).collect();
        let d = Distribution::of(&counts).unwrap();
        assert_eq!((d.count, d.min, d.p50, d.p90, d.p99, d.max), (100, 1, 50, 90, 99, 100));
        assert!((d.mean - 50.5).abs() < 1e-9);
        assert_eq!(d.histogram.iter().map(|b| b.2).sum::<u64>(), 100);
        assert!(d.histogram.len() <= 41 && d.histogram[0].0 == 1);
        let one = Distribution::of(&Counts::from([(7, 3)])).unwrap();
        assert_eq!((one.p50, one.p99, one.histogram.clone()), (7, 7, vec![(7, 8, 3)]));
        assert!(Distribution::of(&Counts::new()).is_none());
    }

    /// A writer that waits 30 steps for its reader; a reader that waits 50
    /// steps for its writer (the word then waits 0); windows of 100 steps.
    #[test]
    fn a_word_waits_from_its_writers_arrival() {
        let (a, b) = (Endpoint::Core(CoreId(0), Port::Right), Endpoint::Core(CoreId(1), Port::Left));
        let mut n = NocStats::new(2, 10, Some(Picos(1000)), Picos::ZERO);
        let write = PortRequest::Write { ports: PortSet::single(Port::Right), value: Word::ZERO };
        n.on_event(&SimEvent::Suspend { time: Picos(200), core: CoreId(0), request: write });
        n.on_event(&SimEvent::Transfer { start: Picos(500), done: Picos(510), from: a, to: b, value: Word::ZERO });
        let read = PortRequest::Read { ports: PortSet::single(Port::Left), kind: ReadKind::Data };
        n.on_event(&SimEvent::Suspend { time: Picos(900), core: CoreId(1), request: read });
        n.on_event(&SimEvent::Transfer { start: Picos(1400), done: Picos(1410), from: a, to: b, value: Word::ZERO });
        let r = n.finish(Picos(2000));
        assert_eq!(r.links[&(a, b)], Counts::from([(30, 1), (0, 1)]));
        let s = r.series.unwrap();
        assert_eq!(s.windows, 2);
        assert_eq!(s.suspended[0], [300, 0]);
        assert_eq!(s.suspended[1], [100, 400]);
        assert_eq!(s.words[&(a, b)], [1, 1]);
        assert!((s.activity(1, 1, 2000) - 0.6).abs() < 1e-9);
    }
}
