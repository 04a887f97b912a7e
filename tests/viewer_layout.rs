//! The Foxglove layout in docs/ does what the README says of it: it plays at 1× (so a 2 ms
//! impact recorded with `--viewer-time-scale 1000` lasts 2 s), and every plot draws recorded
//! fields against simulated time (the payload's `time_s` of the same topic), not log time.

use std::path::Path;

fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `.fbs` file of the table a topic carries.
fn schema_of(topic: &str) -> String {
    match topic {
        "/projectile/state" => read("schemas/fbs/plunge/ProjectileState.fbs"),
        "/energy" => read("schemas/fbs/plunge/Energy.fbs"),
        other => panic!("the layout plots {other}, which this test does not know"),
    }
}

#[test]
fn the_layout_plays_at_the_pace_the_readme_gives_and_plots_simulated_time() {
    let layout: serde_json::Value = serde_json::from_str(&read("docs/foxglove-layout.json")).expect("layout JSON");
    let readme = read("README.md").split_whitespace().collect::<Vec<_>>().join(" ");
    // README: "record with `--viewer-time-scale 1000` … watch it in 2 s" for a ≈ 2 ms impact.
    assert!(readme.contains("`--viewer-time-scale 1000`") && readme.contains("watch it in 2 s"), "README's viewing paragraph changed");
    let speed = layout["playbackConfig"]["speed"].as_f64().expect("playbackConfig.speed");
    let impact_s = 2e-3;
    assert_eq!(impact_s * 1000.0 / speed, 2.0, "a 2 ms impact at scale 1000 plays in 2 s");

    let configs = layout["configById"].as_object().expect("configById");
    let plots: Vec<_> = configs.iter().filter(|(id, _)| id.starts_with("Plot!")).collect();
    assert_eq!(plots.len(), 3, "depth, velocity and energy");
    for (id, plot) in plots {
        assert_eq!(plot["xAxisVal"], "custom", "{id}: x from a message path, not the log time");
        let x = plot["xAxisPath"]["value"].as_str().expect("xAxisPath");
        let (topic, field) = x.rsplit_once('.').expect("topic.field");
        assert_eq!(field, "time_s", "{id}: x is the simulated time");
        let schema = schema_of(topic);
        for path in plot["paths"].as_array().expect("paths") {
            let value = path["value"].as_str().expect("path");
            let (y_topic, y_field) = value.rsplit_once('.').expect("topic.field");
            assert_eq!(y_topic, topic, "{id}: y and x from the same messages");
            assert!(schema.contains(&format!("  {y_field}:")), "{id}: {topic} has no field {y_field}");
        }
    }
    let bed = &configs["3D!plunge-bed"]["topics"];
    assert!(bed.get("/particles/scene").is_some(), "the 3D panel shows the viewer scenes");
}
