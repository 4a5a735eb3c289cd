//! A scenario file (TOML) of either kind, named by its top-level `kind` key:
//! `kind = "saff"` ([`SaffScenario`], the paper's two-mass model) or `kind = "whole-body"`
//! ([`WholeBodyScenario`], a floating-base URDF on its feet). The file is read once; a missing
//! or unknown `kind` is one error naming the file and the key. The checks every kind shares
//! are in [`crate::file`].

use crate::file::{read, scenario_kind};
pub use crate::file::{ScenarioError, ScenarioKind, MAX_STEPS, MAX_SUBSTEPS};
use crate::saff_scenario::SaffScenario;
use crate::whole_body_scenario::WholeBodyScenario;
use std::path::Path;

/// A validated scenario of either kind.
// Loaded once per run: the size of the larger variant does not matter, unboxed they match.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Scenario {
    Saff(SaffScenario),
    WholeBody(WholeBodyScenario),
}

impl Scenario {
    /// Reads a scenario file once and parses it as the kind its `kind` key names.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::parse(&read(path)?, path)
    }

    /// Parses scenario text as the kind its `kind` key names; `path` names it in errors and
    /// anchors the relative paths in it.
    pub fn parse(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        match scenario_kind(text, path)? {
            ScenarioKind::Saff => SaffScenario::from_text(text, path).map(Scenario::Saff),
            ScenarioKind::WholeBody => {
                WholeBodyScenario::from_text(text, path).map(Scenario::WholeBody)
            }
        }
    }

    pub fn kind(&self) -> ScenarioKind {
        match self {
            Scenario::Saff(_) => ScenarioKind::Saff,
            Scenario::WholeBody(_) => ScenarioKind::WholeBody,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAFF: &str = "kind = \"saff\"\nmodel = \"saff\"\nduration = 1.0\n\
                        [controller]\nkind = \"rcf\"\nstiffness = 5000.0\n[reference]\nz_r = 1.0\n";

    fn error(text: &str) -> String {
        let path = Path::new("scenarios/test.toml");
        match Scenario::parse(text, path) {
            Ok(s) => panic!("accepted as {:?}", s.kind()),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn the_kind_key_picks_the_scenario_kind() {
        let scenario = Scenario::parse(SAFF, Path::new("scenarios/test.toml")).unwrap();
        assert_eq!(scenario.kind(), ScenarioKind::Saff);
        assert!(matches!(scenario, Scenario::Saff(s) if s.stiffness == 5000.0));
    }

    #[test]
    fn a_scenario_without_kind_is_one_line_naming_the_file_and_the_key() {
        let message = error(&SAFF.replacen("kind = \"saff\"\n", "", 1));
        assert_eq!(
            message,
            "scenarios/test.toml: kind is missing: a scenario starts with kind = one of \
             \"saff\", \"whole-body\""
        );
    }

    #[test]
    fn an_unknown_kind_is_one_line_naming_the_file_and_the_value() {
        let message = error(&SAFF.replacen("\"saff\"", "\"quadruped\"", 1));
        assert_eq!(
            message,
            "scenarios/test.toml: kind = \"quadruped\" is not one of \"saff\", \"whole-body\""
        );
        let message = error(&SAFF.replacen("\"saff\"", "3", 1));
        assert!(
            message.starts_with("scenarios/test.toml: line 1 `kind = 3`"),
            "{message}"
        );
    }

    #[test]
    fn a_scenario_of_the_other_kind_names_both_kinds() {
        let path = Path::new("scenarios/test.toml");
        let e = WholeBodyScenario::parse(SAFF, path).unwrap_err();
        assert_eq!(
            e.to_string(),
            "scenarios/test.toml: kind = \"saff\": this needs a scenario of kind = \"whole-body\""
        );
    }

    #[test]
    fn the_detection_delay_is_read_from_the_controller_table_and_defaults_to_20_ms() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let read = |name: &str| {
            let path = dir.join(name);
            let text = std::fs::read_to_string(&path).unwrap();
            WholeBodyScenario::parse(&text, &path)
        };
        assert_eq!(read("g1_fall.toml").unwrap().detection_delay, 0.03);
        let biped = read("biped_fall.toml").unwrap();
        assert_eq!(
            biped.detection_delay,
            crate::loop_controller::DETECTION_DELAY
        );
        let path = dir.join("biped_fall.toml");
        let text = std::fs::read_to_string(&path).unwrap().replacen(
            "[controller]\n",
            "[controller]\ndetection_delay = -0.01\n",
            1,
        );
        let message = WholeBodyScenario::parse(&text, &path)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("[controller] detection_delay"),
            "{message}"
        );
    }

    #[test]
    fn errors_in_the_other_keys_keep_their_line() {
        let text = SAFF.replace("stiffness = 5000.0", "stiffness = 5000.0\ngain = 1.0");
        let message = error(&text);
        assert!(
            message.starts_with("scenarios/test.toml: line 7 `gain = 1.0`: unknown field `gain`"),
            "{message}"
        );
    }
}
