//! The run document's types are its schema: the published JSON Schema is
//! the one the types derive, and documents of every kind and every way a run
//! ends read back into the types unchanged (no key the types lack, none
//! missing). `s40 regress` does the same for every pinned scenario.

use s40_scenarios::RunDocument;

#[test]
fn the_published_schema_is_the_types_schema() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/run-document.schema.json");
    let published = std::fs::read_to_string(path).unwrap();
    assert!(
        published == s40_scenarios::document::json_schema(),
        "{path} is not the schema of the run document's types: `cargo run --release -- schema > scenarios/run-document.schema.json`"
    );
}

/// `text`, a document `s40 run --json` printed, read into the types and
/// written again, is the same JSON value.
fn reads_back(file: &str, text: &str) -> RunDocument {
    let value: serde_json::Value = serde_json::from_str(text).unwrap_or_else(|e| panic!("{file}: {e}\n{text}"));
    let doc: RunDocument = serde_json::from_value(value.clone()).unwrap_or_else(|e| panic!("{file}: not a run document: {e}"));
    assert_eq!(serde_json::to_value(&doc).unwrap(), value, "{file}: the document changed on its way through the types");
    doc
}

#[test]
fn documents_of_every_kind_and_ending_read_back_into_the_types() {
    let d = crate::support::tree("doc-types");
    let small = r#"{ "version": 1, "kind": "stereo", "name": "small", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/small.json"), small).unwrap();
    let split = r#"{ "version": 1, "kind": "stereo", "name": "split", "placement": "placement-wta.json", "cost": "sad", "board": "board-2.json", "split": "stripes", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/split.json"), split).unwrap();
    let runs: [(&[&str], i32, &str, &str); 6] = [
        (&["run", "scenarios/stereo/small.json", "--json"], 0, "stereo", "ok"),
        (&["run", "scenarios/stereo/split.json", "--json"], 0, "stereo", "ok"),
        (&["run", "scenarios/stereo/oa-tiles-synthetic.json", "--json"], 0, "oa", "ok"),
        (&["run", "scenarios/demo/placement-relays.json", "--json"], 0, "run", "ok"),
        (&["run", "scenarios/demo/run.json", "--json", "--step-limit", "500"], 4, "run", "step-limit"),
        (&["run", "scenarios/stereo/small.json", "--json", "--step-limit", "5000"], 4, "stereo", "step-limit"),
    ];
    for (args, code, kind, status) in runs {
        let (got, out, err) = crate::support::s40(args, &d);
        assert_eq!(got, code, "{args:?}: {err}");
        let doc = reads_back(args[1], &out);
        assert_eq!((doc.kind.as_str(), doc.status.as_str()), (kind, status), "{args:?}");
        assert_eq!(doc.error.is_some(), status != "ok", "{args:?}");
        if args[1].contains("split") {
            assert_eq!(doc.chips.len(), 2, "a board's document has its chips");
            assert!(doc.cores.iter().all(|c| c.chip.is_some() && c.chip_core.is_some()));
        }
    }
}
