//! README.md documents `campaign.json` field by field: every key `lagoon dock-campaign`
//! writes (from `CampaignReport`) has a row, and every row is a key it writes.

use std::collections::BTreeSet;

mod common;

use lagoon::campaign::{CampaignReport, Trial, TrialResult};
use serde_json::Value;

/// A trial of the given outcome and conditions.
fn trial(index: u32, distance_m: f32, result: TrialResult) -> Trial {
    let docked = result == TrialResult::Docked;
    Trial {
        index,
        seed: u64::from(index) + 7,
        distance_m,
        bearing_deg: 90.0,
        sun_relative_deg: 170.0,
        hs_m: 0.2,
        sun_elevation_deg: -10.0,
        wind_m_s: 4.0,
        current_m_s: 0.1,
        success: docked,
        docked_and_charging: docked,
        charging_fraction: docked.then_some(1.0),
        time_to_dock_s: docked.then_some(30.0),
        simulated_s: 45.0,
        result,
    }
}

/// Every object key in `value`, at any depth, except the keys of maps keyed by data
/// (`by_condition` and `failures`, whose keys are checked on their own).
fn keys(value: &Value, out: &mut BTreeSet<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                out.insert(k.clone());
                if k == "by_condition" {
                    for tally in v.as_object().unwrap().values() {
                        keys(tally, out);
                    }
                } else if k != "failures" {
                    keys(v, out);
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|v| keys(v, out)),
        _ => {}
    }
}

#[test]
fn every_campaign_json_key_is_documented_and_every_documented_key_is_written() {
    let report = CampaignReport::of(vec![
        trial(1, 5.0, TrialResult::Timeout),
        trial(0, 3.0, TrialResult::Docked),
        trial(2, 7.0, TrialResult::LostTarget),
    ]);
    let json = serde_json::to_value(&report).unwrap();
    let mut written = BTreeSet::new();
    keys(&json, &mut written);
    let conditions: BTreeSet<String> = json["by_condition"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    written.extend(conditions.iter().cloned());

    let text = common::readme_section("#### `campaign.json`");
    let documented: BTreeSet<String> = common::documented_names(&text).into_iter().collect();
    assert_eq!(
        documented, written,
        "README.md's campaign.json tables against the keys written"
    );
    // The results `failures` counts by are the documented `result` values.
    let failures: BTreeSet<&str> = json["overall"]["failures"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(failures, BTreeSet::from(["lost_target", "timeout"]));
    let result_row = text
        .lines()
        .find(|l| l.starts_with("| `result` |"))
        .unwrap();
    for name in [
        "docked",
        "lost_target",
        "timeout",
        "missed_grasp",
        "collision",
    ] {
        assert!(result_row.contains(&format!("`{name}`")), "{name}");
    }
    // The documented order of the top-level fields is the file's.
    let top: Vec<&String> = json.as_object().unwrap().keys().collect();
    assert_eq!(top.len(), 3);
    let serialized = serde_json::to_string_pretty(&report).unwrap();
    let at = |k: &str| serialized.find(&format!("\"{k}\"")).unwrap();
    assert!(at("trials") < at("overall") && at("overall") < at("by_condition"));
}
