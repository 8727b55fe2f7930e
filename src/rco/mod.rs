//! LLM-RCO: risk-averse control override under perception deficits (the paper's Sections 3–4
//! and Appendix A.1–A.2). One file per module as the paper names them:
//!
//! | file | owns |
//! |---|---|
//! | [`hazard_inference`] | hazards `[{object, motion}]` and the strategy: types |
//! | [`short_term_motion_planner`] | condition–action sequences S, stop-observe-move waits |
//! | [`action_condition_verifier`] | deficit consistency and the immediate-hazard ratio |
//! | [`safety_constraint_module`] | SC and the Table A.2 / Equations 7–9 transforms |
//! | [`action_mapping`] | Table A.1 pedals, PID steering, route agreement |
//! | [`reasoner`] | the trait of the three LLM calls, JSON schemas |
//! | [`ledger`] | the reasoner-neutral ledger of calls, failures, refusals, latency, tokens and cost |
//! | [`refusal`] | why a parsed reply was refused: a reason key and the detail |
//! | [`rules`] | the offline commonsense reasoner |
//! | [`controller`] | override and the plan/act machine |
//! | [`scene`] | what RCO and reasoners see: regions, detections, navigation, surroundings |
//! | [`signal_heads`] | the heads governing the approach, and the memory of the last one read |
//! | [`deficit_regions`] | deficit regions found in the pixels |
//! | `range` | free distance ahead from depth |
//! | [`trace`] | the decision trace and the counts |

pub mod action_condition_verifier;
pub mod action_mapping;
pub mod controller;
pub mod deficit_regions;
pub mod hazard_inference;
pub mod ledger;
pub(crate) mod range;
pub mod reasoner;
pub mod refusal;
pub mod rules;
pub mod safety_constraint_module;
pub mod scene;
pub mod short_term_motion_planner;
pub mod signal_heads;
pub mod trace;

use crate::kinds::bounds::within;
use serde::{Deserialize, Serialize};

pub use controller::{Handover, Rco};
pub use ledger::ReasonerLedger;
pub use reasoner::{ImageRef, Reasoner, ReasonerError, ReasonerExchange};
pub use trace::{RcoStats, TickTrace};

use action_condition_verifier::VerifierConfig;
use deficit_regions::RegionDetector;
use safety_constraint_module::TransformGains;

/// Which of the four modules run (the paper's Table 3 ablation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Modules {
    /// HI: hazard inference. Off: the planner gets no hazards and the `move` strategy.
    pub hazard_inference: bool,
    /// ST: the short-term motion planner. Off: the base agent's action goes through (with SC).
    pub short_term_planner: bool,
    /// AV: the action condition verifier. Off: S runs to its end, triggers are not checked.
    pub verifier: bool,
    /// SC: the safety constraints. Off: actions are not transformed.
    pub safety_constraints: bool,
}

impl Default for Modules {
    fn default() -> Self {
        Self {
            hazard_inference: true,
            short_term_planner: true,
            verifier: true,
            safety_constraints: true,
        }
    }
}

impl Modules {
    /// Switches off the modules named in `list` (`hi`, `st`, `av`, `sc`, comma separated).
    ///
    /// # Errors
    /// An unknown name.
    pub fn without(mut self, list: &str) -> Result<Self, String> {
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match name.to_ascii_lowercase().as_str() {
                "hi" => self.hazard_inference = false,
                "st" => self.short_term_planner = false,
                "av" => self.verifier = false,
                "sc" => self.safety_constraints = false,
                other => {
                    return Err(format!(
                        "unknown LLM-RCO module {other:?}: expected hi, st, av or sc"
                    ));
                }
            }
        }
        Ok(self)
    }
}

/// LLM-RCO's own settings, whatever reasoner answers it (`rco run --rco-config FILE` reads
/// them from TOML, beside the reasoner's choice and its endpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RcoConfig {
    /// Modules on and off.
    pub modules: Modules,
    /// Most pairs in S.
    pub step_limit: usize,
    /// Duration of one step of S (s); none: one control step, the paper's one pair per
    /// timestep.
    pub step_s: Option<f64>,
    /// k: frames given to hazard inference.
    pub history_frames: usize,
    /// Time between the frames given to hazard inference (s): the paper's clips are 1 fps.
    pub history_spacing_s: f64,
    /// Take every n-th perception frame into the history instead of spacing them in time.
    pub history_stride: Option<usize>,
    /// Frames in a row without a deficit that hand control back.
    pub release_frames: u32,
    /// How often the safety constraints are regenerated (s).
    pub constraint_period_s: f64,
    /// How long past a wait to keep waiting for the move trigger before replanning (s).
    pub max_extra_wait_s: f64,
    /// How long to brake after a reasoner failure before replanning (s).
    pub fallback_s: f64,
    /// Verifier settings.
    pub verifier: VerifierConfig,
    /// Deficit-region detector settings.
    pub detector: RegionDetector,
    /// Δ_throttle, Δ_brake.
    pub gains: TransformGains,
    /// Keep the per-tick decision trace.
    pub trace: bool,
}

impl Default for RcoConfig {
    fn default() -> Self {
        Self {
            modules: Modules::default(),
            step_limit: 20,
            step_s: None,
            history_frames: 5,
            history_spacing_s: 1.0,
            history_stride: None,
            release_frames: 10,
            constraint_period_s: 1.0,
            max_extra_wait_s: 20.0,
            fallback_s: 0.5,
            verifier: VerifierConfig::default(),
            detector: RegionDetector::default(),
            gains: TransformGains::default(),
            trace: true,
        }
    }
}

/// `value` must be within `lo..=hi`.
fn count_within<T: PartialOrd + std::fmt::Display>(
    key: &str,
    value: T,
    lo: T,
    hi: T,
) -> Result<(), String> {
    if lo <= value && value <= hi {
        Ok(())
    } else {
        Err(format!("{key} = {value} must be within {lo}..={hi}"))
    }
}

impl RcoConfig {
    /// The one check of the settings, whether they came from a file or from flags: every
    /// count and duration in a range LLM-RCO can run with.
    ///
    /// # Errors
    /// The first setting out of range, named as the file names it.
    pub fn validate(&self) -> Result<(), String> {
        count_within("step_limit", self.step_limit, 1, 100)?;
        if let Some(step_s) = self.step_s {
            within("step_s", step_s, 0.01, 5.0)?;
        }
        count_within("history_frames", self.history_frames, 1, 32)?;
        within("history_spacing_s", self.history_spacing_s, 0.0, 60.0)?;
        if let Some(stride) = self.history_stride {
            count_within("history_stride", stride, 1, 100)?;
        }
        count_within("release_frames", self.release_frames, 1, 10_000)?;
        within("constraint_period_s", self.constraint_period_s, 0.0, 3600.0)?;
        within("max_extra_wait_s", self.max_extra_wait_s, 0.0, 3600.0)?;
        within("fallback_s", self.fallback_s, 0.05, 60.0)?;
        let v = &self.verifier;
        within("verifier.max_shift_px", v.max_shift_px, 0.0, 1000.0)?;
        within("verifier.hazard_ratio", v.hazard_ratio, 0.0, 1.0)?;
        if let Some(c) = v.hazard_cameras.iter().find(|c| **c > 2) {
            return Err(format!(
                "verifier.hazard_cameras names camera {c}: cameras are 0 (left), 1 (front), 2 (right)"
            ));
        }
        count_within("verifier.ring_px", v.ring_px, 1, 64)?;
        count_within("verifier.search_px", v.search_px, 0, 64)?;
        within("verifier.flat_cost", v.flat_cost, 0.0, 1e6)?;
        count_within("verifier.motion_px", v.motion_px, 0, 1000)?;
        within(
            "verifier.max_object_speed_mps",
            v.max_object_speed_mps,
            0.0,
            100.0,
        )?;
        let d = &self.detector;
        count_within("detector.min_blocks", d.min_blocks, 1, 10_000)?;
        within("detector.blur_gradient[0]", d.blur_gradient[0], 0.0, 1e6)?;
        within("detector.blur_gradient[1]", d.blur_gradient[1], 0.0, 1e6)?;
        within("detector.blur_sharpness", d.blur_sharpness, 0.0, 1e6)?;
        within("gains.delta_throttle", self.gains.delta_throttle, 0.0, 1.0)?;
        within("gains.delta_brake", self.gains.delta_brake, 0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_out_of_range_are_refused_by_name() {
        assert!(RcoConfig::default().validate().is_ok());
        for (c, key) in [
            (
                RcoConfig {
                    step_limit: 0,
                    ..Default::default()
                },
                "step_limit",
            ),
            (
                RcoConfig {
                    step_s: Some(0.0),
                    ..Default::default()
                },
                "step_s",
            ),
            (
                RcoConfig {
                    history_spacing_s: -1.0,
                    ..Default::default()
                },
                "history_spacing_s",
            ),
            (
                RcoConfig {
                    fallback_s: f64::NAN,
                    ..Default::default()
                },
                "fallback_s",
            ),
        ] {
            assert!(c.validate().unwrap_err().starts_with(key), "{key}");
        }
    }

    #[test]
    fn ablation_names_switch_modules_off() {
        let m = Modules::default().without("hi, SC").unwrap();
        assert!(!m.hazard_inference && m.short_term_planner && m.verifier && !m.safety_constraints);
        assert!(Modules::default().without("xx").unwrap_err().contains("xx"));
        assert_eq!(Modules::default().without("").unwrap(), Modules::default());
    }

    #[test]
    fn config_round_trips_through_toml() {
        let c = RcoConfig {
            step_limit: 3,
            ..Default::default()
        };
        let text = toml::to_string(&c).unwrap();
        let back: RcoConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
        assert!(toml::from_str::<RcoConfig>("stepp_limit = 3").is_err());
    }
}
