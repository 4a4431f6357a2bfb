//! Reports: the summary by golden file, the heatmap's pixels, the trace's order.

use crate::support::Mem;
use s40_engine::Picos;
use s40_mapping::load_placement;
use s40_reports::trace::{ChromeTrace, Tracks};
use s40_reports::{heatmap, summary};

/// The demo pipeline with its roles far apart, loaded.
fn relay_placement() -> s40_mapping::LoadedRun {
    let root = env!("CARGO_MANIFEST_DIR");
    let files = Mem(["relay", "demo/square", "demo/accumulate"]
        .iter()
        .map(|n| (format!("../../programs/{n}.fs"), std::fs::read_to_string(format!("{root}/programs/{n}.fs")).unwrap()))
        .collect());
    let text = std::fs::read_to_string(format!("{root}/scenarios/demo/placement-relays.json")).unwrap();
    load_placement("placement-relays.json", &text, &files).unwrap()
}

fn relay_run() -> (s40_engine::ChipReport, s40_engine::Grid, Vec<summary::CoreRole>, Vec<s40_engine::CoreId>, Vec<u8>) {
    let run = relay_placement();
    let mut sim = run.builder.clone().build().unwrap();
    let tracks = Tracks {
        title: "relays".into(),
        cores: sim.grid().ids().map(|i| i.to_string()).collect(),
        programmed: vec![true; 40],
        devices: run.builder.devices().iter().map(|d| d.name.clone()).collect(),
        grid: sim.board().clone(),
    };
    let mut t = ChromeTrace::new(Vec::new(), (Picos(0), Picos(u64::MAX)), tracks, None, u64::MAX);
    sim.run(&mut t).unwrap();
    let trace = t.finish().unwrap();
    let roles = run.roles.iter().map(|r| summary::CoreRole { core: r.core.0, name: r.core.to_string(), role: r.role.clone(), program: r.program.clone() }).collect();
    let relays = run.relays.iter().map(|r| r.core).collect();
    (sim.report(), sim.grid(), roles, relays, trace)
}

#[test]
fn summary_markdown_golden() {
    let (r, _, roles, _, _) = relay_run();
    let md = summary::markdown("placement-relays.json", &[], &[], &r, &roles);
    crate::support::golden("summary-relays.md", &md);
}

#[test]
fn heatmap_cells_have_their_activity_colour() {
    let (r, grid, _, relays, _) = relay_run();
    let png = heatmap::png(&r, grid, "t", &relays, heatmap::Theme::Dark).unwrap();
    let img = image::load_from_memory(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), heatmap::size(grid));
    // Core 17 (square) is the busy one; sample its cell's lower right corner, clear of text and arrows.
    for id in [17u16, 33] {
        let c = &r.cores[id as usize];
        let (cx, cy) = heatmap::centre(grid, s40_engine::CoreId(id));
        let px = img.get_pixel((cx + 60) as u32, (cy + 40) as u32);
        let want = heatmap::colour(c.activity);
        assert_eq!((px[0], px[1], px[2]), (want.0, want.1, want.2), "core {id} at {:.1}%", c.activity * 100.0);
    }
    assert!(r.cores[17].activity > 0.5 && r.cores[33].activity == 0.0);
    let svg = heatmap::svg(&r, grid, "t", &relays, heatmap::Theme::Dark).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("17 square"));
}

#[test]
fn trace_parses_and_is_ordered() {
    let (_, _, _, _, trace) = relay_run();
    let v: serde_json::Value = serde_json::from_slice(&trace).unwrap();
    let events = v["traceEvents"].as_array().unwrap();
    let mut last_slice: std::collections::HashMap<u64, f64> = Default::default();
    let mut spans: std::collections::HashMap<u64, Vec<(f64, f64)>> = Default::default();
    let mut ends = vec![];
    let mut last_flow = 0.0;
    let (mut slices, mut flows) = (0, 0);
    for e in events {
        let ts = e["ts"].as_f64().unwrap_or(0.0);
        match e["ph"].as_str().unwrap() {
            "X" => {
                let tid = e["tid"].as_u64().unwrap();
                // Microseconds as floats: allow rounding in the last digit.
                assert!(ts + 1e-9 >= *last_slice.get(&tid).unwrap_or(&0.0), "slices of core {tid} out of order");
                let end = ts + e["dur"].as_f64().unwrap();
                last_slice.insert(tid, end);
                spans.entry(tid).or_default().push((ts, end));
                if e["name"] != "suspended" {
                    assert!(e["args"]["direction"].is_string() && e["args"]["port"].is_string(), "{e}");
                    assert!(e["args"]["to"].is_string() || e["args"]["from"].is_string(), "{e}");
                }
                slices += 1;
            }
            "s" => {
                assert!(ts >= last_flow);
                last_flow = ts;
                flows += 1;
                ends.push((e["tid"].as_u64().unwrap(), ts));
            }
            "f" => ends.push((e["tid"].as_u64().unwrap(), ts)),
            "M" => {}
            other => panic!("unexpected phase {other}"),
        }
    }
    assert_eq!(flows, 1100, "11 core-to-core links on the way carry 100 words each");
    assert!(slices > 1000);
    // Every arrow starts and ends strictly inside a slice of its track, so Perfetto keeps it.
    let inside = |(tid, ts): &(u64, f64)| spans.get(tid).is_some_and(|v| v.iter().any(|&(a, b)| a < *ts && *ts < b));
    assert_eq!(ends.iter().filter(|e| inside(e)).count(), 2 * flows, "flow ends outside every slice");
    assert!(events.iter().any(|e| e["name"] == "process_name" && e["args"]["name"] == "relays"));
}

#[test]
fn a_trace_at_its_size_limit_stops_and_stays_valid() {
    let (_, _, _, _, full) = relay_run();
    let mut sim = relay_placement().builder.build().unwrap();
    let grid = sim.board().clone();
    let tracks = Tracks { title: "cut".into(), cores: grid.ids().map(|i| i.to_string()).collect(), programmed: vec![true; 40], devices: vec![], grid: grid.clone() };
    let t = ChromeTrace::new(Vec::new(), (Picos(0), Picos(u64::MAX)), tracks.clone(), None, 20_000);
    let v = s40_reports::vcd::Vcd::new(Vec::new(), (Picos(0), Picos(u64::MAX)), &tracks.cores, grid.clone(), 20_000);
    let mut obs = (t, v);
    sim.run(&mut obs).unwrap();
    assert!(obs.0.cut_at().is_some() && obs.1.cut_at().is_some());
    let cut = obs.0.finish().unwrap();
    assert!(cut.len() < 22_000 && cut.len() < full.len() / 4, "{} bytes", cut.len());
    let parsed: serde_json::Value = serde_json::from_slice(&cut).unwrap();
    assert!(parsed["traceEvents"].as_array().unwrap().len() > 10);
    // The VCD's head (every signal's definition) comes first, whatever the limit.
    let vcd = obs.1.finish().unwrap();
    let head = String::from_utf8_lossy(&vcd).find("$enddefinitions").unwrap();
    assert!(vcd.len() < head + 22_000, "{} bytes, {head} of them the head", vcd.len());
}

#[test]
fn plots_decode_and_vcd_parses() {
    let (r, grid, roles, _, _) = relay_run();
    for (png, svg) in [s40_reports::plots::power("t", &r, &roles).unwrap(), s40_reports::plots::ports("t", &r, &s40_engine::Board::single(grid), &roles).unwrap()] {
        let img = image::load_from_memory(&png).unwrap();
        assert!(img.width() >= 1000 && img.height() >= 360);
        assert!(svg.starts_with("<svg"));
    }
    // Utilisation and VCD from one more run of the same chip.
    let root = env!("CARGO_MANIFEST_DIR");
    let files = crate::support::Mem(["relay", "demo/square", "demo/accumulate"]
        .iter()
        .map(|n| (format!("../../programs/{n}.fs"), std::fs::read_to_string(format!("{root}/programs/{n}.fs")).unwrap()))
        .collect());
    let text = std::fs::read_to_string(format!("{root}/scenarios/demo/placement-relays.json")).unwrap();
    let mut sim = load_placement("p.json", &text, &files).unwrap().builder.build().unwrap();
    let names: Vec<String> = grid.ids().map(|i| format!("{i} core")).collect();
    let vcd = s40_reports::vcd::Vcd::new(Vec::new(), (Picos(0), Picos(u64::MAX)), &names, s40_engine::Board::single(grid), u64::MAX);
    let mut obs = (vcd, s40_reports::plots::Utilisation::new(40, Picos(1600)));
    sim.run(&mut obs).unwrap();
    let report = sim.report();
    let (w, used, act) = obs.1.finish(Picos(report.end_ps));
    assert!(used > 10 && w >= 1600);
    let mean: f64 = act[17].iter().sum::<f64>() / used as f64;
    assert!((mean - report.cores[17].activity).abs() < 0.02, "binned {mean} vs counted {}", report.cores[17].activity);
    let (png, _) = s40_reports::plots::utilisation("t", &report, &(w, used, act), &roles).unwrap();
    assert!(image::load_from_memory(&png).is_ok());
    let text = String::from_utf8(obs.0.finish().unwrap()).unwrap();
    assert!(text.starts_with("$timescale 1ps $end\n$scope module chip $end\n"));
    assert!(text.contains("$enddefinitions $end"));
    let mut last = 0u64;
    let mut stamps = 0;
    for line in text.lines().filter(|l| l.starts_with('#')) {
        let t: u64 = line[1..].parse().unwrap();
        assert!(t > last || stamps == 0, "time goes forward");
        last = t;
        stamps += 1;
    }
    assert!(stamps > 1000, "{stamps}");
    assert!(text.lines().any(|l| l.starts_with('b') && l.contains(' ')), "word values dumped");
    // Every word a core moves flips its `moved` bit: square (core 17) reads and writes 100 words each.
    let code17 = text.lines().skip_while(|l| !l.starts_with("$scope module 17_core")).find(|l| l.ends_with(" moved $end")).unwrap().split(' ').nth(3).unwrap().to_string();
    let flips = text.lines().skip_while(|l| *l != "$end").filter(|l| l.len() == code17.len() + 1 && l.ends_with(code17.as_str()) && (l.starts_with('0') || l.starts_with('1'))).count();
    assert_eq!(flips, 200, "one flip per word core 17 moved");
}

/// `run --json` and `summary.json` are one document, numbers as numbers, for a
/// stereo frame, obstacle avoidance with tiles and a plain run alike.
#[test]
fn the_run_document_is_the_same_on_stdout_and_in_summary_json() {
    let d = crate::support::tree("run-doc");
    let small = r#"{ "version": 1, "kind": "stereo", "name": "small", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/small.json"), small).unwrap();
    for (file, kind) in [("scenarios/stereo/small.json", "stereo"), ("scenarios/stereo/oa-tiles-synthetic.json", "oa"), ("scenarios/demo/run.json", "run")] {
        let out_dir = format!("r-{kind}");
        let (code, out, err) = crate::support::s40(&["run", file, "--json", "--report", &out_dir], &d);
        assert_eq!(code, 0, "{file}: {err}");
        let printed: serde_json::Value = serde_json::from_str(&out).unwrap();
        let written: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join(&out_dir).join("summary.json")).unwrap()).unwrap();
        assert_eq!(printed, written, "{file}");
        assert_eq!(printed["schema"], "s40-run/1");
        assert_eq!((printed["kind"].as_str(), printed["status"].as_str()), (Some(kind), Some("ok")));
        assert!(printed["chip"]["steps"].as_u64().unwrap() > 0 && printed["chip"]["power_mw"].as_f64().unwrap() > 0.0);
        assert_eq!(printed["cores"].as_array().unwrap().len(), 40);
        if kind != "run" {
            let r = &printed["results"];
            assert_eq!(r["bit_exact"], true, "{file}: {r}");
            assert_eq!(r["words_exact"], r["words_expected"], "{file}: {r}");
            let steps = printed["figures"].as_array().unwrap().iter().find(|f| f["key"].as_str().is_some_and(|k| k.starts_with("steps_per_"))).unwrap();
            assert_eq!(steps["value"].as_f64(), printed["chip"]["steps"].as_f64());
        }
        if kind == "stereo" {
            let csv = |name: &str| std::fs::read_to_string(d.join(&out_dir).join(name)).unwrap();
            let cores = csv("cores.csv");
            assert_eq!(cores.lines().count(), 41);
            assert!(cores.starts_with("chip,core,x,y,") && cores.lines().nth(13).is_some_and(|l| l.starts_with(",12,")), "a chip name (none on a lone chip) and a core number: {cores}");
            let links = csv("links.csv");
            // 33 roles: two rings of 8 links, 16 PE links, lin and rin to pe0 (one link each), pe15 to dout.
            assert_eq!(links.lines().count(), 1 + 34, "{links}");
            let routed = links.lines().find(|l| l.starts_with("pe15.succ -> dout.in,true,pe15,dout,")).unwrap();
            assert_eq!(routed.split(',').nth(11), Some("1"), "one relay: {routed}");
            assert!(links.lines().next().is_some_and(|h| h.contains("a_read_blocked_ns")), "{links}");
            assert!(csv("roles.csv").lines().any(|l| l.starts_with(",pe,16,")));
        }
        if kind == "oa" {
            assert_eq!(printed["results"]["oa_values"].as_array().unwrap().len(), 49);
            assert!(printed["results"]["oa_winner_stripe"].is_u64());
        }
    }
}

/// A browser on the PATH: `chromium` (Debian's package) or `chromium-browser`.
fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser"].into_iter().find(|b| std::process::Command::new(b).arg("--version").output().is_ok_and(|o| o.status.success()))
}

/// `report.html` opens in headless Chromium with no console message, shows
/// every section, loads nothing from the network, and gives a screenshot
/// (kept in the test's folder, its path printed). Skipped, saying so, where
/// no Chromium is installed; `.ci/run` installs it and sets
/// `S40_REQUIRE_CHROMIUM=1`, so that there it must run.
#[test]
fn the_html_report_renders_in_a_headless_browser() {
    let Some(browser) = chromium() else {
        assert!(std::env::var_os("S40_REQUIRE_CHROMIUM").is_none(), "S40_REQUIRE_CHROMIUM is set but no chromium is on the PATH");
        // Straight to stderr: the test harness captures eprintln!, and a skip must show.
        let _ = std::io::Write::write_all(&mut std::io::stderr(), b"SKIPPED: no chromium on the PATH (Debian: apt-get install chromium); .ci/run installs it\n");
        return;
    };
    let d = crate::support::tree("html");
    let small = r#"{ "version": 1, "kind": "stereo", "name": "small <frame> & co", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/small.json"), small).unwrap();
    let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "r"], &d);
    assert_eq!(code, 0, "{err}");
    let page = d.join("r/report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http") && !html.contains("<script"), "the page must not reach the network");
    let url = format!("file://{}", page.display());
    let common = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--enable-logging=stderr", "--v=0"];
    let dom = std::process::Command::new(browser).args(common).args(["--dump-dom", &url]).output().unwrap();
    let (dom_text, log) = (String::from_utf8_lossy(&dom.stdout), String::from_utf8_lossy(&dom.stderr));
    assert!(dom.status.success(), "{log}");
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    for id in ["summary", "figures", "picture-heatmap", "picture-power", "picture-ports", "picture-utilisation", "picture-depth", "table-roles-csv", "table-links-csv", "table-cores-csv", "files"] {
        assert!(dom_text.contains(&format!("id=\"{id}\"")), "no #{id} in the rendered page");
    }
    assert!(dom_text.contains("small &lt;frame&gt; &amp; co") && dom_text.contains("bit-exact") && dom_text.contains("pe15.succ -&gt; dout.in"));
    let shot = d.join("report.png");
    let out = std::process::Command::new(browser).args(common).args(["--window-size=1400,3000", &format!("--screenshot={}", shot.display()), &url]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(&shot).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1400, 3000));
    // Not a blank page: the heatmap's dark cells are on it.
    assert!(img.pixels().filter(|p| p[0] < 80 && p[1] < 80 && p[2] < 80).count() > 10_000);
    eprintln!("screenshot of report.html: {}", shot.display());
}

/// `--trace-gz` writes the same trace, compressed, as `trace.json.gz`.
#[test]
fn a_gzip_trace_holds_the_plain_trace() {
    let d = crate::support::tree("gz");
    for (out, extra) in [("plain", None), ("gz", Some("--trace-gz"))] {
        let mut args = vec!["run", "scenarios/demo/run.json", "--report", out];
        args.extend(extra);
        let (code, _, err) = crate::support::s40(&args, &d);
        assert_eq!(code, 0, "{err}");
    }
    let plain = std::fs::read(d.join("plain/trace.json")).unwrap();
    let mut unzipped = vec![];
    std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(std::fs::File::open(d.join("gz/trace.json.gz")).unwrap()), &mut unzipped).unwrap();
    assert_eq!(unzipped, plain);
    assert!(!d.join("gz/trace.json").exists());
    assert!(std::fs::read_to_string(d.join("gz/report.html")).unwrap().contains("href=\"trace.json.gz\""));
}

/// Every signal's value in a VCD after the changes stamped at or before `t`.
fn vcd_state(text: &str, t: u64) -> std::collections::BTreeMap<String, String> {
    let mut state = std::collections::BTreeMap::new();
    for line in text.lines().skip_while(|l| !l.starts_with("$dumpvars")).skip(1) {
        if let Some(stamp) = line.strip_prefix('#') {
            if stamp.parse::<u64>().unwrap() > t {
                break;
            }
        } else if let Some((v, code)) = line.strip_prefix('b').and_then(|l| l.split_once(' ')) {
            state.insert(code.to_string(), v.to_string());
        } else if line.len() >= 2 && (line.starts_with('0') || line.starts_with('1')) {
            state.insert(line[1..].to_string(), line[..1].to_string());
        }
    }
    state
}

/// A VCD whose window starts late opens with every core's state at its start.
#[test]
fn a_late_vcd_window_starts_from_the_true_state() {
    let mut sim = relay_placement().builder.build().unwrap();
    let grid = sim.board().clone();
    let names: Vec<String> = grid.ids().map(|i| i.to_string()).collect();
    let from = Picos(3000 * 1600);
    let full = s40_reports::vcd::Vcd::new(Vec::new(), (Picos(0), Picos(u64::MAX)), &names, grid.clone(), u64::MAX);
    let late = s40_reports::vcd::Vcd::new(Vec::new(), (from, Picos(u64::MAX)), &names, grid.clone(), u64::MAX);
    let mut obs = (full, late);
    sim.run(&mut obs).unwrap();
    let (full, late) = (String::from_utf8(obs.0.finish().unwrap()).unwrap(), String::from_utf8(obs.1.finish().unwrap()).unwrap());
    let (a, b) = (vcd_state(&full, from.0), vcd_state(&late, from.0));
    assert!(a.values().filter(|v| *v == "1").count() > 5, "some cores are suspended then");
    assert_eq!(a, b);
    assert!(!late.lines().any(|l| l.strip_prefix('#').is_some_and(|t| t.parse::<u64>().unwrap() < from.0)), "nothing before the window");
}

/// A report folder written again holds one run: the files only the earlier
/// run wrote (its depth map, its trace) go.
#[test]
fn a_report_folder_written_again_holds_only_the_new_run() {
    let d = crate::support::tree("reuse");
    let small = r#"{ "version": 1, "kind": "stereo", "name": "small", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/small.json"), small).unwrap();
    let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "r"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(d.join("r/depth.png").is_file() && d.join("r/trace.json").is_file());
    let (code, _, err) = crate::support::s40(&["run", "scenarios/demo/run.json", "--report", "r", "--trace-gz"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("report written to r"), "{err}");
    for gone in ["depth.png", "depth.pgm", "depth-map.png", "trace.json"] {
        assert!(!d.join("r").join(gone).exists(), "{gone} of the earlier run is still there");
    }
    assert!(d.join("r/trace.json.gz").is_file() && d.join("r/report.html").is_file());
}

/// A trace window given in steps runs again on a second thread beside the
/// whole run (`-j 2`): the report is the one-thread report, byte for byte,
/// for a window inside the run and one past its end, and no note says the
/// run took one thread.
#[test]
fn a_trace_window_replayed_beside_the_run_is_the_one_thread_report() {
    let d = crate::support::tree("beside");
    let small = r#"{ "version": 1, "kind": "stereo", "name": "small", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/small.json"), small).unwrap();
    for (from, to) in [("60000", "70000"), ("100000", "900000")] {
        let mut reports = vec![];
        for j in ["1", "2"] {
            let dir = format!("r{from}-{j}");
            let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", &dir, "--trace-from", from, "--trace-to", to, "-j", j], &d);
            assert_eq!(code, 0, "{err}");
            assert!(j == "1" || !err.contains("took one thread"), "-j {j}: {err}");
            reports.push(["trace.json", "trace.vcd", "summary.json"].map(|f| std::fs::read(d.join(&dir).join(f)).unwrap()));
        }
        assert!(reports[0][0].len() > 100_000, "window {from}..{to}: a trace of {} bytes", reports[0][0].len());
        for (k, f) in ["trace.json", "trace.vcd", "summary.json"].iter().enumerate() {
            assert!(reports[0][k] == reports[1][k], "window {from}..{to}: {f} differs on two threads");
        }
    }
}

/// A trace window replayed from a cut at its start (the direct engine up to
/// the window, the reference engine from there) writes the bytes of one
/// replayed from step 0: on the relays, on a stereo frame early and late,
/// and on a board whose chips trade over SerDes, where a cut with a SerDes
/// word crossing into the window is refused, saying so.
#[test]
fn a_trace_window_from_a_cut_is_the_replay_from_step_0() {
    let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stereo");
    let load = |name: &str| {
        let text = std::fs::read_to_string(base.join(name)).unwrap();
        let input = s40_mapping::InputFile::parse(name, text).unwrap();
        let folder = s40_mapping::Folder { base: base.clone() };
        let exp = s40_scenarios::Experiment::load(&input, s40_scenarios::Inputs::new(&folder, &base), &s40_scenarios::Kinds::builtin()).unwrap();
        exp.scenario.chip().builder.clone()
    };
    let (stereo, board) = (load("sad-synthetic-wta.json"), load("sad-synthetic-deep32.json"));
    let relays = relay_placement().builder;
    let windows: [(&s40_engine::ChipBuilder, u64, u64); 10] = [
        (&relays, 1000, 4000),
        (&relays, 3000, 7000),
        (&relays, 9000, 20000),
        (&stereo, 20_000, 23_000),
        (&stereo, 123_457, 127_000),
        (&stereo, 600_001, 604_000),
        (&stereo, 1_500_000, 1_503_000),
        (&board, 400_000, 402_000),
        (&board, 1_000_001, 1_002_000),
        (&board, 1_700_017, 1_702_000),
    ];
    let (mut cut_ok, mut refused) = (0, vec![]);
    for (builder, from, to) in windows {
        let (a, b) = (Picos(from * 1600), Picos(to * 1600));
        let writers = |sim: &s40_engine::Simulation| {
            let grid = sim.board().clone();
            let names: Vec<String> = grid.ids().map(|i| format!("core{}", i.0)).collect();
            let tracks = Tracks { title: "cut".into(), cores: names.clone(), programmed: vec![true; names.len()], devices: builder.devices().iter().map(|d| d.name.clone()).collect(), grid: grid.clone() };
            let counters = s40_reports::trace::Counters { bin: Picos(200 * 1600), active_mw: 4.5, suspended_mw: 0.0001 };
            (ChromeTrace::new(Vec::new(), (a, b), tracks, Some(counters), u64::MAX), s40_reports::vcd::Vcd::new(Vec::new(), (a, b), &names, grid, u64::MAX))
        };
        let window = builder.clone().engine(s40_engine::Engine::Reference).step_limit(to);
        let mut whole = window.clone().build().unwrap();
        let mut want = writers(&whole);
        let _ = whole.run(&mut want);
        let mut cut = window.build().unwrap();
        let mut got = writers(&cut);
        match cut.cut_at(a) {
            Ok(cores) => {
                got.0.start_from(&cores);
                got.1.start_from(&cores);
                cut_ok += 1;
            }
            Err(why) => {
                refused.push(format!("{from}: {why}"));
                continue;
            }
        }
        let _ = cut.run(&mut got);
        let (want_json, got_json) = (want.0.finish().unwrap(), got.0.finish().unwrap());
        let (want_vcd, got_vcd) = (String::from_utf8(want.1.finish().unwrap()).unwrap(), String::from_utf8(got.1.finish().unwrap()).unwrap());
        assert!(want_json.len() > 10_000, "window {from}..{to}: {} bytes", want_json.len());
        assert!(want_vcd == got_vcd, "window {from}..{to}: the VCDs differ first at line {:?}", want_vcd.lines().zip(got_vcd.lines()).position(|(x, y)| x != y));
        assert!(want_json == got_json, "window {from}..{to}: the Chrome traces differ");
    }
    assert!(cut_ok >= windows.len() - 2, "{cut_ok} cut; refused: {refused:?}");
    assert!(refused.iter().all(|r| r.contains("SerDes")), "only a board's SerDes word may refuse a cut: {refused:?}");
}

/// The trace of a window, written from a run stopped at the window's end and
/// closed with each core's latest transfer from a whole direct-engine run
/// (what `run --report` does), holds the same events as the trace of a whole
/// reference-engine run, for windows at the start, in the middle and past the end.
#[test]
fn a_trace_cut_at_the_window_end_is_the_whole_runs() {
    let run = relay_placement();
    let mut whole = run.builder.clone().build().unwrap();
    let mut last = s40_reports::trace::LastTransfers::new(40);
    whole.run(&mut last).unwrap();
    assert_eq!(whole.report().engine, "direct");
    let tracks = |sim: &s40_engine::Simulation| Tracks {
        title: "relays".into(),
        cores: sim.grid().ids().map(|i| i.to_string()).collect(),
        programmed: vec![true; 40],
        devices: run.builder.devices().iter().map(|d| d.name.clone()).collect(),
        grid: sim.board().clone(),
    };
    let events = |bytes: Vec<u8>| {
        let doc: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        let mut v: Vec<String> = doc["traceEvents"].as_array().unwrap().iter().map(|e| e.to_string()).collect();
        v.sort();
        v
    };
    for (from, to) in [(0u64, 2000u64), (3000, 7000), (9000, 20000)] {
        let (a, b) = (Picos(from * 1600), Picos(to * 1600));
        let mut reference = run.builder.clone().engine(s40_engine::Engine::Reference).build().unwrap();
        let mut t = ChromeTrace::new(Vec::new(), (a, b), tracks(&reference), None, u64::MAX);
        reference.run(&mut t).unwrap();
        let want = events(t.finish().unwrap());
        let mut cut = run.builder.clone().engine(s40_engine::Engine::Reference).step_limit(to).build().unwrap();
        let mut t = ChromeTrace::new(Vec::new(), (a, b), tracks(&cut), None, u64::MAX);
        let _ = cut.run(&mut t);
        t.close_at_window_end(|c, since| last.moves_after(c, since));
        let got = events(t.finish().unwrap());
        assert!(want.len() > 40, "window {from}..{to}: {} events", want.len());
        assert_eq!(got, want, "window {from}..{to}");
    }
}

/// On a board the tables keep their shape: a chip name and a core number
/// in `cores.csv` and `links.csv`, and `roles.csv` per chip and pooled.
#[test]
fn a_board_report_has_the_tables_of_a_chip_per_chip() {
    let d = crate::support::small_stripes_tree("board-tables");
    let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/sad-synthetic-4stripes.json", "--report", "rep"], &d);
    assert_eq!(code, 0, "{err}");
    let csv = |name: &str| std::fs::read_to_string(d.join("rep").join(name)).unwrap();
    let cores = csv("cores.csv");
    assert_eq!(cores.lines().count(), 1 + 160);
    assert!(cores.lines().any(|l| l.starts_with("c,12,")), "chip `c`, core 12: {cores}");
    let roles = csv("roles.csv");
    let chips: std::collections::BTreeSet<&str> = roles.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(chips.into_iter().collect::<Vec<_>>(), ["(all)", "a", "b", "c", "d"], "{roles}");
    let pe = |chip: &str| roles.lines().find(|l| l.starts_with(&format!("{chip},pe,"))).unwrap().split(',').nth(2).unwrap().parse::<u32>().unwrap();
    assert_eq!((pe("a"), pe("(all)")), (16, 64), "{roles}");
    let links = csv("links.csv");
    assert!(links.lines().skip(1).all(|l| ["a", "b", "c", "d"].contains(&l.split(',').nth(4).unwrap())), "{links}");
    // The trace: a process per chip, named; a thread per core named `chip:core role`, in its chip's process.
    let trace: serde_json::Value = serde_json::from_str(&csv("trace.json")).unwrap();
    let events = trace["traceEvents"].as_array().unwrap();
    let process = |pid: u64| events.iter().find(|e| e["name"] == "process_name" && e["pid"] == pid).map(|e| e["args"]["name"].as_str().unwrap().to_string());
    assert!(process(3).unwrap().ends_with(": chip c"), "{:?}", process(3));
    assert!(process(5).is_none());
    let thread = events.iter().find(|e| e["name"] == "thread_name" && e["args"]["name"].as_str().unwrap().starts_with("c:12 ")).unwrap();
    assert_eq!(thread["pid"], 3, "{thread}");
    assert!(events.iter().filter(|e| e["ph"] == "X").all(|e| e["pid"].as_u64().unwrap() == 1 + e["tid"].as_u64().unwrap() / 40), "every slice in its chip's process");
    // The VCD: a scope per chip, in it a scope per core named by role, the handshake per port.
    let vcd = csv("trace.vcd");
    assert!(vcd.contains("$scope module c $end\n$scope module"), "a scope per chip");
    let pe0 = vcd.split("$scope module c $end").nth(1).unwrap();
    assert!(pe0.contains("$scope module pe0 $end") && pe0.contains("$var string 1 "), "c.pe0 with a named side");
    assert!(vcd.contains("$scope module right $end\n$var wire 1 ") && vcd.contains(" transfer $end"));
    let _ = std::fs::remove_dir_all(&d);
}

/// A CSV as rows of cells by column name.
fn csv_rows(text: &str) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| head.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

/// The statistics of a report run against the engine's own counters: each
/// core's activity over the windows of `series-cores.csv` is its
/// `active_pct` in `cores.csv`, the words of `series-links.csv` are the
/// words the chip moved, and `latency.csv` counts one word a pixel and
/// every word of every link. A warm-up leaves its windows and words out.
#[test]
fn report_statistics_agree_with_the_engines_counters() {
    let d = crate::support::tree("stats");
    let small = r#"{ "version": 1, "kind": "stereo", "name": "small", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/small.json"), small).unwrap();
    let (code, out, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "r", "--stats-window", "700"], &d);
    assert_eq!(code, 0, "{err}");
    let read = |p: &str| std::fs::read_to_string(d.join(p)).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&read("r/summary.json")).unwrap();
    let steps = doc["chip"]["steps"].as_u64().unwrap();
    // Activity: the windows' mean, weighted by their length, against the whole-run counter.
    let series = csv_rows(&read("r/series-cores.csv"));
    let cores = csv_rows(&read("r/cores.csv"));
    let mut checked = 0;
    for c in cores.iter().filter(|c| !c["role"].is_empty()) {
        let (mut busy, mut span) = (0.0, 0.0);
        for w in series.iter().filter(|w| w["core"] == c["core"]) {
            let len = w["to_step"].parse::<f64>().unwrap() - w["from_step"].parse::<f64>().unwrap();
            busy += w["activity_pct"].parse::<f64>().unwrap() * len;
            span += len;
        }
        let (binned, counted) = (busy / span, c["active_pct"].parse::<f64>().unwrap());
        assert!((binned - counted).abs() < 0.5, "core {} ({}): {binned} % in windows, {counted} % counted", c["core"], c["role"]);
        checked += 1;
    }
    assert!(checked > 30, "{checked}");
    assert_eq!(series.iter().map(|w| w["window"].parse::<u64>().unwrap()).max().unwrap() + 1, steps.div_ceil(700));
    let links = csv_rows(&read("r/series-links.csv"));
    let words: u64 = links.iter().map(|l| l["words"].parse::<u64>().unwrap()).sum();
    assert_eq!(words, doc["chip"]["words_moved"].as_u64().unwrap(), "every word the chip moved, in some window");
    // Latency: one sample a pixel, every word of every link.
    let latency = csv_rows(&read("r/latency.csv"));
    assert_eq!(latency[0]["what"], "pixel");
    assert_eq!(latency[0]["count"], "576");
    assert_eq!(doc["latency"]["pixel"]["count"], 576);
    let link_words: u64 = latency[1..].iter().map(|l| l["count"].parse::<u64>().unwrap()).sum();
    assert_eq!(link_words, words);
    let p = &doc["latency"]["pixel"];
    assert!(p["min"].as_u64() <= p["p50"].as_u64() && p["p50"].as_u64() <= p["p99"].as_u64() && p["p99"].as_u64() <= p["max"].as_u64() && p["max"].as_u64().unwrap() < steps, "{p}");
    let hist: u64 = csv_rows(&read("r/latency-histogram.csv")).iter().filter(|b| b["what"] == "pixel").map(|b| b["count"].parse::<u64>().unwrap()).sum();
    assert_eq!(hist, 576);
    assert!(out.contains("latency   camera to depth map: p50 ") && out.contains("over 576 pixels"), "{out}");
    assert!(image::load_from_memory(&std::fs::read(d.join("r/latency.png")).unwrap()).is_ok());
    // The trace's counter tracks: activity of programmed cores, the chip's power, words a second per link.
    let trace: serde_json::Value = serde_json::from_str(&read("r/trace.json")).unwrap();
    let counters: Vec<&serde_json::Value> = trace["traceEvents"].as_array().unwrap().iter().filter(|e| e["ph"] == "C").collect();
    assert!(counters.iter().any(|e| e["name"] == "power mW (estimate)"));
    assert!(counters.iter().any(|e| e["name"].as_str().unwrap().ends_with("pe3 activity %")));
    assert!(counters.iter().any(|e| e["name"].as_str().unwrap().starts_with("words/s ")));
    assert!(!counters.iter().any(|e| e["name"].as_str().unwrap().contains("(idle)")), "idle cores get no counter");
    // A warm-up: fewer pixels and words, and no window before it.
    let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "w", "--stats-window", "700", "--warmup", "7000"], &d);
    assert_eq!(code, 0, "{err}");
    let warm: serde_json::Value = serde_json::from_str(&read("w/summary.json")).unwrap();
    assert_eq!(warm["latency"]["warmup_steps"], 7000);
    assert!(warm["latency"]["pixel"]["count"].as_u64().unwrap() < 576);
    assert!(csv_rows(&read("w/series-cores.csv")).iter().all(|w| w["from_step"].parse::<u64>().unwrap() >= 7000));
    let _ = std::fs::remove_dir_all(&d);
}

/// The default trace window of a stereo frame starts at row 2, when every
/// row ring holds a row; `--trace-rows` picks rows; rows a run lacks are refused.
#[test]
fn the_trace_window_follows_the_frame_rows() {
    let d = crate::support::tree("trace-rows");
    let small = r#"{ "version": 1, "kind": "stereo", "name": "small", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    std::fs::write(d.join("scenarios/stereo/small.json"), small).unwrap();
    let window = |out: &str| -> (u64, u64) {
        let line = out.lines().find(|l| l.starts_with("trace     steps ")).unwrap_or_else(|| panic!("{out}"));
        let nums: Vec<u64> = line["trace     steps ".len()..].split(" to ").map(|n| n.split(' ').next().unwrap().replace(',', "").parse().unwrap()).take(2).collect();
        (nums[0], nums[1])
    };
    let (code, out, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "r"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("from row 2's first camera word"), "{out}");
    let (a, b) = window(&out);
    assert!(a > 0 && b - a == 20_000, "{a}..{b}");
    let (code, out, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "r", "--trace-rows", "3..5"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("(rows 3 to 4: the first camera word in to the last depth word out)"), "{out}");
    let (c, e) = window(&out);
    assert!(c > a && e > c, "rows 3..5 come after row 2: {c}..{e} against {a}");
    let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "x", "--trace-rows", "10..13"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--trace-rows 10..13: the frame has rows 0..12") && err.lines().count() == 1, "{err}");
    let (code, _, err) = crate::support::s40(&["run", "scenarios/demo/run.json", "--report", "x", "--trace-rows", "0..1"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("this run has no frame rows"), "{err}");
    assert!(!d.join("x").exists(), "refused before the run: the report folder is not even taken");
    let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/small.json", "--report", "x", "--trace-rows", "4..2"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("give rows as A..B with A < B"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The trace's counter tracks obey `--trace-max` as its slices do, and a
/// statistics window longer than the trace window is the trace window (no
/// overflow, no bins before the window).
#[test]
fn counter_tracks_keep_to_the_size_limit_and_the_window() {
    let d = crate::support::tree("counters");
    let run = r#"{ "version": 1, "cores": [{ "core": 0, "role": "copy", "program": "../../programs/relay.fs", "ports": { "in": "west", "out": "south" } }],
      "devices": [{ "name": "src", "kind": "source", "core": 0, "side": "west", "rate-bps": 225000, "words": [1, 2, 3, 4] }, { "name": "out", "kind": "sink", "core": 0, "side": "south" }] }"#;
    std::fs::write(d.join("scenarios/demo/slow.json"), run).unwrap();
    let (code, _, err) = crate::support::s40(&["run", "scenarios/demo/slow.json", "--report", "r", "--trace-from", "0", "--trace-to", "200000", "--stats-window", "1", "--trace-max", "1"], &d);
    assert_eq!(code, 0, "{err}");
    let size = std::fs::metadata(d.join("r/trace.json")).unwrap().len();
    assert!(size < 1_100_000, "{size} bytes against --trace-max 1");
    let (code, _, err) = crate::support::s40(&["run", "scenarios/demo/run.json", "--report", "w", "--trace-from", "10", "--trace-to", "100", "--stats-window", "18446744073709551615"], &d);
    assert_eq!(code, 0, "{err}");
    let trace: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("w/trace.json")).unwrap()).unwrap();
    let ts: Vec<f64> = trace["traceEvents"].as_array().unwrap().iter().filter(|e| e["ph"] == "C").map(|e| e["ts"].as_f64().unwrap()).collect();
    assert!(!ts.is_empty() && ts.iter().all(|&t| t >= 0.016 - 1e-9), "every counter inside the window: {ts:?}");
    let _ = std::fs::remove_dir_all(&d);
}
