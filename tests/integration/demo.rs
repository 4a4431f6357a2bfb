//! The built-in demo: its output against an independent computation, and its
//! pinned figures.

use s40_engine::{NoObserver, Simulation};
use s40_mapping::load_run;

/// The demo chip, built from the files in the repository.
pub fn demo() -> Simulation {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/scenarios/demo/run.json")).unwrap();
    let files = crate::support::Mem(
        ["relay", "demo/square", "demo/accumulate"]
            .iter()
            .map(|n| {
                let path = format!("../../programs/{n}.fs");
                let src = std::fs::read_to_string(format!("{root}/programs/{n}.fs")).unwrap();
                (path, src)
            })
            .collect(),
    );
    load_run("run.json", &text, &files).unwrap().builder.build().unwrap()
}

#[test]
fn demo_outputs_running_sums_of_squares() {
    let mut sim = demo();
    let f = sim.run(&mut NoObserver).unwrap();
    let got: Vec<u32> = f.sinks[0].words.iter().map(|(_, w)| w.get()).collect();
    let expect: Vec<u32> = (1u64..=100)
        .scan(0u64, |sum, x| {
            *sum = (*sum + x * x) % (1 << 18);
            Some(*sum as u32)
        })
        .collect();
    assert_eq!(got, expect);
    assert!(f.undelivered.is_empty());
}

/// The demo pipeline as a scenario kind of its own, added by implementing
/// one trait: its file names the run file and how many numbers to square,
/// and it measures its sums against the running sums of squares.
#[derive(Debug)]
struct Pipeline {
    numbers: u64,
    chip: s40_mapping::LoadedRun,
}

#[derive(serde::Deserialize)]
struct PipelineFile {
    run: String,
    numbers: u64,
}

impl s40_scenarios::Scenario for Pipeline {
    fn kind() -> &'static str {
        "pipeline"
    }

    fn load(input: &s40_mapping::InputFile, inputs: s40_scenarios::Inputs<'_>) -> Result<Pipeline, s40_scenarios::ScenarioError> {
        let f: PipelineFile = input.typed()?;
        let run_text = inputs.files.read(&f.run).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&run_text).unwrap();
        v["devices"][0]["words"] = (1..=f.numbers).collect::<Vec<u64>>().into();
        let chip = s40_mapping::load_run(&f.run, &v.to_string(), &s40_mapping::Relative::to(inputs.files, &f.run))?;
        Ok(Pipeline { numbers: f.numbers, chip })
    }

    fn title(&self) -> String {
        format!("squares of 1..{}", self.numbers)
    }

    fn chip(&self) -> &s40_mapping::LoadedRun {
        &self.chip
    }

    fn chip_mut(&mut self) -> &mut s40_mapping::LoadedRun {
        &mut self.chip
    }

    fn measure(&self, file: &str, sim: &Simulation, result: Result<s40_engine::Finished, s40_engine::SimError>) -> s40_scenarios::Measured {
        let output: Vec<u32> = sim.sinks()[0].words.iter().map(|(_, w)| w.get()).collect();
        let expect: Vec<u32> = (1..=self.numbers)
            .scan(0u64, |sum, x| {
                *sum = (*sum + x * x) % (1 << 18);
                Some(*sum as u32)
            })
            .collect();
        let mut summary = s40_reports::run_summary::Summary::default();
        summary.line("pipeline", format!("{} ({file})", self.title()));
        summary.line("sums", format!("{} of {} as expected", output.iter().zip(&expect).filter(|(a, b)| a == b).count(), expect.len()));
        let (report, chips, stop) = (sim.report(), sim.chip_reports(), result.err());
        let mismatch = (output != expect).then(|| "the sums differ from the running sums of squares".to_string());
        let doc = s40_scenarios::RunDocument::new(s40_scenarios::document::DocParts {
            file,
            title: &self.title(),
            kind: "pipeline",
            chip: &self.chip,
            report: &report,
            stop: stop.as_ref(),
            mismatch: mismatch.as_deref(),
            figures: &[],
            results: Default::default(),
            sinks: &sim.sinks(),
            chips: &chips,
        });
        s40_scenarios::Measured { report, chips, stop, mismatch, figures: vec![], summary, doc, output, files: vec![], pixel_latency: vec![], row_times: vec![] }
    }
}

#[test]
fn a_new_scenario_kind_is_one_trait() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = s40_mapping::Folder { base: root.join("scenarios/demo") };
    let base = root.join("scenarios/demo");
    let inputs = s40_scenarios::Inputs::new(&files, &base);
    let kinds = s40_scenarios::Kinds::builtin().with::<Pipeline>();
    let text = r#"{ "kind": "pipeline", "run": "run.json", "numbers": 40 }"#;
    let input = s40_mapping::InputFile::parse("squares.json", text.to_string()).unwrap();
    let exp = s40_scenarios::Experiment::load(&input, inputs, &kinds).unwrap_or_else(|e| panic!("{e}"));
    let m = exp.run().unwrap();
    assert!(m.stop.is_none() && m.mismatch.is_none(), "{:?} {:?}", m.stop, m.mismatch);
    assert_eq!(m.output.len(), 40);
    assert!(m.summary.text().starts_with("pipeline  squares of 1..40 (squares.json)\nsums      40 of 40 as expected\n"), "{}", m.summary.text());
    // Without the kind registered, the file is refused, naming the kinds known.
    let e = s40_scenarios::Experiment::load(&input, inputs, &s40_scenarios::Kinds::builtin()).unwrap_err().to_string();
    assert_eq!(e, r#"squares.json: `kind`: "pipeline" is not a scenario kind ("stereo", "oa" are)"#);
}
