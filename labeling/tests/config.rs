//! The shipped config files parse, carry the table of reference-behaviour §6, and reject unknown keys.

use std::path::PathBuf;

use mlmap_labeling::{LabelingConfig, LabelingError, SensorModel, BUILTIN_CONFIG_NAMES};

fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/labeling")
}

#[test]
fn every_shipped_file_parses_and_matches_its_builtin() {
    for name in BUILTIN_CONFIG_NAMES {
        let path = config_dir().join(format!("{name}.yaml"));
        let from_file = LabelingConfig::from_file(&path).unwrap();
        assert_eq!(from_file, LabelingConfig::builtin(name).unwrap(), "{name}");
    }
}

#[test]
fn parameters_match_the_original_table() {
    // name, normals radius, θ_crit, h_crit, windows, crit cells, ρ_crit, rough radius
    let table = [
        ("tartan_air", 0.12, 1.0, 0.12, 0.11, 4, 0.05, 0.15),
        ("kitti", 0.3, 1.2, 0.4, 0.3, 4, 0.6, 0.5),
        ("kitti_06", 0.3, 0.8, 0.2, 0.3, 4, 0.08, 0.5),
        ("kitti_07", 0.3, 1.5, 0.3, 0.3, 4, 0.3, 0.5),
        ("kitti_09", 0.3, 1.5, 0.4, 0.3, 4, 0.45, 0.5),
        ("robot", 0.05, 1.0, 0.12, 0.04, 4, 0.05, 0.05),
    ];
    for (name, normals, theta, h, window, cells, rho, rough) in table {
        let t = LabelingConfig::builtin(name).unwrap().traversability;
        assert_eq!(t.surface_normals.radius, normals, "{name}");
        assert_eq!(t.slope.critical_value, theta, "{name}");
        assert_eq!(t.step.critical_value, h, "{name}");
        assert_eq!(t.step.first_window_radius, window, "{name}");
        assert_eq!(t.step.second_window_radius, window, "{name}");
        assert_eq!(t.step.critical_cell_number, cells, "{name}");
        assert_eq!(t.roughness.critical_value, rho, "{name}");
        assert_eq!(t.roughness.estimation_radius, rough, "{name}");
        assert_eq!(t.threshold, 0.5);
    }
    let tartan = LabelingConfig::builtin("tartan_air").unwrap();
    assert_eq!(tartan.elevation_map.resolution, 0.1);
    assert_eq!(tartan.elevation_map.sensor_processor, SensorModel::Perfect);
    assert_eq!(tartan.traversability, mlmap_labeling::TraversabilityParams::tartan_air());
    let kitti = LabelingConfig::builtin("kitti").unwrap();
    assert_eq!(kitti.elevation_map, mlmap_labeling::ElevationMapParams::kitti());
    assert_eq!(kitti.traversability, mlmap_labeling::TraversabilityParams::kitti());
}

#[test]
fn unknown_key_is_an_error_naming_the_key_and_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(config_dir().join("tartan_air.yaml"))
        .unwrap()
        .replace("critical_cell_number: 4", "critical_cell_number: 4\n    critical_cell_count: 4");
    let path = dir.path().join("typo.yaml");
    std::fs::write(&path, text).unwrap();
    let err = LabelingConfig::from_file(&path).unwrap_err();
    assert!(matches!(err, LabelingError::ConfigParse { .. }));
    let message = err.to_string();
    assert!(message.contains("critical_cell_count"), "{message}");
    assert!(message.contains("typo.yaml"), "{message}");
}

#[test]
fn unknown_keys_are_rejected_in_every_section() {
    let cases = [
        "elevation_map: { resolution: 0.1, lenght_in_x: 3.0 }\ntraversability: {}",
        "elevation_map: { sensor_processor: { type: laser, min_radius: 0.1, beam_angle: 0.0, beam_constant: 0.0, gain: 1 } }",
        "projection: { height_check: true }",
        "extra_section: 1",
    ];
    for (text, key) in cases.iter().zip(["lenght_in_x", "gain", "height_check", "extra_section"]) {
        let message = LabelingConfig::from_yaml_str(text, "inline.yaml").unwrap_err().to_string();
        assert!(message.contains(key), "{key}: {message}");
        assert!(message.contains("inline.yaml"), "{message}");
    }
}

#[test]
fn invalid_values_name_the_parameter_and_the_file() {
    let text = std::fs::read_to_string(config_dir().join("kitti.yaml"))
        .unwrap()
        .replace("resolution: 0.2", "resolution: -0.2");
    let message = LabelingConfig::from_yaml_str(&text, "neg.yaml").unwrap_err().to_string();
    assert!(message.contains("elevation_map.resolution") && message.contains("neg.yaml"), "{message}");
    let missing = LabelingConfig::from_file(config_dir().join("no_such.yaml")).unwrap_err();
    assert!(matches!(missing, LabelingError::ConfigIo { .. }));
    assert!(LabelingConfig::builtin("mars").is_err());
}

#[test]
fn robot_config_radii_are_below_a_tenth_of_a_metre_cell_as_its_file_warns() {
    use mlmap_labeling::{compute_traversability, GridGeometry, GridLayer};
    let config = LabelingConfig::builtin("robot").unwrap();
    let g = GridGeometry::new([0.0, 0.0], config.elevation_map.resolution, [20, 20]).unwrap();
    // A 1 m wall: with radii smaller than a cell every filter sees one cell only.
    let layer = GridLayer::from_fn(g, |x, _| if x > 1.0 { 1.0 } else { 0.0 });
    let map = compute_traversability(&layer, &config.traversability).unwrap();
    assert!(map.traversability.values().iter().all(|&t| (t - 1.0).abs() < 1e-6));
}
