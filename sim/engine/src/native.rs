//! Native code on the direct engine: which cores get it, when, and the
//! compiled code shared between cores (the `s40-jit` crate makes it).
//!
//! Heads up! read the `s40-jit` crate docs first.
//!
//! Native code pays where a core computes for long between port accesses:
//! entering and leaving it costs about what the interpreter spends on a few
//! opcodes, and an access itself stays with the interpreter. The stereo
//! pipelines' cores run about five opcodes between accesses, and there a
//! frame measured 15 % more instructions on native code than on the
//! interpreter (compiles aside); a core looping on arithmetic runs several
//! times as fast. So each core is watched in windows of 64 computes
//! (`WARM`; while undecided a core runs at most 1 µs at a time, so one that
//! never waits is watched too): when a window averaged at least 60 ns of
//! simulated time (`LONG`, some 40 opcodes), the core gets native code made
//! from the RAM words it has fetched; after 4 short windows (`LOOKS`) it
//! stays on the interpreter. A core with code has it made again when it has
//! fetched words the code lacks or stored into one it has (it is stale, and
//! runs on the interpreter until then), at most 8 times (`BUILDS`); it goes
//! back to the interpreter for good when a window was short, or when its
//! code is stale past that. The code is looked up by what it is made from
//! (`Key`), so cores that run one program share one compile. The
//! reference engine never runs native code: it stays the interpreter's
//! oracle, and every golden holds on both.

#[cfg(feature = "native")]
pub(crate) use with::{Natives, Slot};
#[cfg(not(feature = "native"))]
pub(crate) use without::{Natives, Slot};

/// Without the `native` feature: every core on the interpreter.
#[cfg(not(feature = "native"))]
mod without {
    use s40_core::{Core, Picos, Step};

    /// No native code.
    #[derive(Clone, Debug, Default)]
    pub(crate) struct Natives;

    /// A core that never gets native code.
    #[derive(Clone, Debug, Default)]
    pub(crate) struct Slot;

    impl Slot {
        pub(crate) fn watched(&self) -> bool {
            false
        }

        pub(crate) fn has_code(&self) -> bool {
            false
        }

        pub(crate) fn run(&mut self, core: &mut Core, _: &mut Natives, now: &mut Picos, limit: Picos, counts: &mut [u64; 32]) -> Step {
            core.run(now, limit, counts)
        }
    }
}

#[cfg(feature = "native")]
mod with {
    use s40_core::{Core, Picos, Step};
    use s40_jit::{Key, Native};
    use std::collections::HashMap;
    use std::sync::Arc;

    /// Computes of a core between looks at whether it should have native code.
    pub(crate) const WARM: u32 = 64;
    /// Simulated time a compute must average for its core to get native code:
    /// forty of the cheapest opcodes at DB001's 1.5 ns.
    pub(crate) const LONG: Picos = Picos(60_000);
    /// The longest a core runs at once while it is being looked at.
    const SPAN: Picos = Picos(1_000_000);
    /// Looks at a core that computes briefly before it stays on the interpreter.
    pub(crate) const LOOKS: u8 = 4;
    /// Code made for one core at most.
    pub(crate) const BUILDS: u8 = 8;

    /// One core's native code, if any, and what decides it.
    #[derive(Clone, Debug, Default)]
    pub(crate) struct Slot {
        code: Option<Arc<Native>>,
        /// Computes since the last look, and the simulated time they took.
        calls: u32,
        busy: Picos,
        looks: u8,
        builds: u8,
    }

    /// The code made in a run, by what it was made from (`None`: cranelift
    /// refused it, and those cores stay on the interpreter).
    #[derive(Clone, Debug, Default)]
    pub(crate) struct Natives {
        made: HashMap<Key, Option<Arc<Native>>>,
    }

    impl Natives {
        fn get(&mut self, key: Key) -> Option<Arc<Native>> {
            self.made.entry(key).or_insert_with_key(|key| Native::compile(key).ok().map(Arc::new)).clone()
        }
    }

    impl Slot {
        /// Whether the core runs through [`Slot::run`]: it has native code or
        /// is still looked at. A core left on the interpreter takes the engine's
        /// loop and its one inlined copy of the interpreter (a second copy
        /// inlined beside it cost a frame 7 % more instructions).
        #[inline(always)]
        pub(crate) fn watched(&self) -> bool {
            self.code.is_some() || self.looks < LOOKS
        }

        /// Whether the core has native code.
        pub(crate) fn has_code(&self) -> bool {
            self.code.is_some()
        }

        /// Run `core` as [`Core::run`] does, on native code where it has it.
        #[inline(always)]
        pub(crate) fn run(&mut self, core: &mut Core, natives: &mut Natives, now: &mut Picos, limit: Picos, counts: &mut [u64; 32]) -> Step {
            loop {
                // While undecided, a core runs at most `SPAN` at a time, so one
                // that never waits on a port is looked at too.
                let until = if self.code.is_none() { limit.min(*now + SPAN) } else { limit };
                let from = *now;
                let step = match &self.code {
                    Some(code) => s40_jit::run(core, code, now, until, counts),
                    None => core.run_noting(now, until, counts),
                };
                self.busy += *now - from;
                self.calls += 1;
                if self.calls >= WARM {
                    self.look(core, natives);
                }
                match step {
                    Step::Retired(_) if until < limit && *now <= limit => {}
                    step => return step,
                }
                if self.looks >= LOOKS && self.code.is_none() {
                    return core.run(now, limit, counts);
                }
            }
        }

        /// Every [`WARM`] computes: make code for `core` if it computes long
        /// and has none, or if its code lacks words it has fetched or it is stale.
        #[inline(never)]
        fn look(&mut self, core: &mut Core, natives: &mut Natives) {
            let long = self.busy.0 >= LONG.0 * u64::from(self.calls);
            (self.calls, self.busy) = (0, Picos::ZERO);
            let due = match &self.code {
                None => {
                    self.looks += 1;
                    long
                }
                Some(code) => core.stale() || core.fetched() & !code.entries() != 0,
            };
            if self.code.is_some() && (!long || (due && self.builds >= BUILDS)) {
                // Its computes have become short, or its code is stale for
                // good: the interpreter from now on.
                (self.code, self.looks) = (None, LOOKS);
                return;
            }
            if !due || self.builds >= BUILDS || core.fetched() == 0 {
                return;
            }
            self.builds += 1;
            self.code = natives.get(Key::of(core));
            if let Some(code) = &self.code {
                core.watch(code.words());
            }
        }
    }
}
