//! Parameters from the ROS parameter server, with the original names.
//!
//! The node's private namespace (`~`, where the launch files' `<rosparam>`
//! put the method and dataset YAML files) is read as one configuration, the
//! same [`RawConfig`] the offline tools use. A parameter mlmap does not know
//! is reported by name and ignored; an ill-typed one (the original's
//! `free_thresh: "free_thresh"`) falls back to its default with a warning.

use anyhow::{anyhow, Result};
use mlmap::config::{is_known, RawConfig};
use serde_yaml_ng::{Mapping, Number, Value};

/// Converts an XML-RPC value (what the parameter server returns) to YAML.
fn to_yaml(v: &xml_rpc::Value) -> Value {
    use xml_rpc::Value as X;
    match v {
        X::Int(i) => Value::Number(Number::from(*i as i64)),
        X::Bool(b) => Value::Bool(*b),
        X::String(s) | X::DateTime(s) => Value::String(s.clone()),
        X::Double(d) => Value::Number(Number::from(*d)),
        X::Base64(b) => Value::Sequence(b.iter().map(|x| Value::Number(Number::from(*x as i64))).collect()),
        X::Array(a) => Value::Sequence(a.iter().map(to_yaml).collect()),
        X::Struct(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            Value::Mapping(keys.into_iter().map(|k| (Value::String(k.clone()), to_yaml(&m[k]))).collect())
        }
    }
}

/// Builds a configuration from a private-namespace parameter tree. Unknown
/// names are returned (sorted) rather than failing, so a node can report them.
pub fn config_from_tree(tree: &xml_rpc::Value, source: &str) -> Result<(RawConfig, Vec<String>)> {
    let Value::Mapping(all) = to_yaml(tree) else {
        return Ok((RawConfig::default(), Vec::new()));
    };
    let mut known = Mapping::new();
    let mut unknown = Vec::new();
    for (k, v) in all {
        let name = k.as_str().unwrap_or_default().to_string();
        if is_known(&name) {
            known.insert(k, v);
        } else {
            unknown.push(name);
        }
    }
    let mut cfg = RawConfig::default();
    let text = serde_yaml_ng::to_string(&Value::Mapping(known))?;
    cfg.load_str(&text, source)?;
    Ok((cfg, unknown))
}

/// The node's private parameters as a configuration; unknown and ill-typed
/// parameters are logged with their names.
pub fn node_config() -> Result<RawConfig> {
    let source = format!("ROS parameters of {}", rosrust::name());
    let tree = match rosrust::param("~") {
        Some(p) => p.get_raw().unwrap_or(xml_rpc::Value::Struct(Default::default())),
        None => return Err(anyhow!("cannot resolve the private namespace of {}", rosrust::name())),
    };
    let (cfg, unknown) = config_from_tree(&tree, &source)?;
    for name in unknown {
        rosrust::ros_err!("{source}: unknown parameter `{}/{name}`, ignored", rosrust::name());
    }
    for w in mlmap::setup::warnings(&cfg) {
        rosrust::ros_warn!("{w}");
    }
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use xml_rpc::Value as X;

    #[test]
    fn tree_to_config_with_unknown_and_ill_typed() {
        let tree = X::Struct(
            [
                ("resolution".to_string(), X::Double(0.2)),
                ("block_depth".to_string(), X::Int(3)),
                ("free_thresh".to_string(), X::String("free_thresh".into())),
                ("frame_id".to_string(), X::String("odom".into())),
                ("bogus".to_string(), X::Bool(true)),
            ]
            .into_iter()
            .collect(),
        );
        let (cfg, unknown) = config_from_tree(&tree, "test").unwrap();
        assert_eq!(unknown, vec!["bogus".to_string()]);
        assert_eq!(cfg.f64_or("resolution", 0.0), 0.2);
        assert_eq!(cfg.i64_or("block_depth", 0), 3);
        assert_eq!(cfg.str_or("frame_id", ""), "odom");
        assert!(!cfg.has("free_thresh"));
        assert!(cfg.warnings[0].contains("free_thresh"), "{:?}", cfg.warnings);
    }
}
