//! The physics loop: one MuJoCo model and data with the ego sedan bound to it. Each step
//! runs the tyre model on the commanded action, writes the four axle-force actuators, steps
//! MuJoCo, and checks the state stayed finite. Same model, seed and controls give a
//! bit-identical state, which [`Simulation::state_digest`] fingerprints.

use mujoco_rs::prelude::*;
use sha2::{Digest, Sha256};

use crate::vehicle::{Action, EgoHandles, EgoState, SedanParams, TyreModel};

/// Errors of the physics loop.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The ego car is not in the model, or its parameters are wrong.
    #[error("binding the ego sedan to the model: {0}")]
    Ego(#[from] crate::vehicle::ego::EgoError),
    /// The sedan's parameters are not physical.
    #[error("reading the sedan's parameters: {0}")]
    Params(#[from] crate::vehicle::params::ParamsError),
    /// The state became NaN or infinite, or MuJoCo reset it after a bad acceleration.
    #[error("physics diverged at t = {time_s:.3} s: {what}")]
    Diverged {
        /// Simulation time of the step.
        time_s: f64,
        /// What was found.
        what: String,
    },
    /// The road friction coefficient is not physical.
    #[error("road friction coefficient {0} is outside 0.05..=1.5")]
    BadFriction(f64),
}

/// One simulated world with the ego sedan.
pub struct Simulation {
    data: MjData<Box<MjModel>>,
    ego: EgoHandles,
    tyres: TyreModel,
    road_mu: f64,
    last_action: Action,
    steps: u64,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("time_s", &self.time_s())
            .field("road_mu", &self.road_mu)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// Binds the ego sedan in `model` and starts at the model's initial state.
    ///
    /// # Errors
    /// [`SimError`] when the sedan is missing or `road_mu` is not physical.
    pub fn new(model: MjModel, road_mu: f64) -> Result<Self, SimError> {
        let ego = EgoHandles::find(&model)?;
        let params = SedanParams::from_model(&model)?;
        let mut data = MjData::new(Box::new(model));
        data.forward();
        let mut sim = Self {
            data,
            ego,
            tyres: TyreModel::new(params),
            road_mu: 0.9,
            last_action: Action::default(),
            steps: 0,
        };
        sim.set_road_friction(road_mu)?;
        Ok(sim)
    }

    /// The compiled model.
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }

    /// The MuJoCo data (state) of the world.
    pub fn data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// Mutable MuJoCo data, for the renderer's scene update.
    pub fn data_mut(&mut self) -> &mut MjData<Box<MjModel>> {
        &mut self.data
    }

    /// Sets a material's colour and emission (traffic-light lamps). Returns false, changing
    /// nothing, when the id is out of range. Rendering reads materials every frame; the physics
    /// never does.
    pub fn set_material(&mut self, material: usize, rgba: [f32; 4], emission: f32) -> bool {
        if material >= self.data.model().nmat() as usize {
            return false;
        }
        // SAFETY: colour and emission of an existing material are rendering-only values; no
        // structural field of the model changes.
        let model = unsafe { self.data.model_mut() };
        model.mat_rgba_mut()[material] = rgba;
        model.mat_emission_mut()[material] = emission;
        true
    }

    /// Places mocap body `mocap` at (`x_m`, `y_m`, `z_m`) with heading `yaw_rad`.
    pub fn set_mocap_pose(&mut self, mocap: usize, x_m: f64, y_m: f64, z_m: f64, yaw_rad: f64) {
        let (s, c) = (yaw_rad / 2.0).sin_cos();
        if let Some(p) = self.data.mocap_pos_mut().get_mut(mocap) {
            *p = [x_m, y_m, z_m];
        }
        if let Some(q) = self.data.mocap_quat_mut().get_mut(mocap) {
            *q = [c, 0.0, 0.0, s];
        }
    }

    /// The ego car's handles.
    pub fn ego(&self) -> &EgoHandles {
        &self.ego
    }

    /// The ego car's physical parameters.
    pub fn sedan(&self) -> &SedanParams {
        self.tyres.params()
    }

    /// Physics time step (s).
    pub fn timestep_s(&self) -> f64 {
        self.model().opt().timestep
    }

    /// Simulation time (s).
    pub fn time_s(&self) -> f64 {
        self.data.time()
    }

    /// Physics steps taken since the start.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The tyre–road friction coefficient in force.
    pub fn road_friction(&self) -> f64 {
        self.road_mu
    }

    /// Sets the tyre–road friction coefficient (dry ≈ 0.9, wet ≈ 0.6).
    ///
    /// # Errors
    /// [`SimError::BadFriction`] outside 0.05..=1.5.
    pub fn set_road_friction(&mut self, mu: f64) -> Result<(), SimError> {
        if !(0.05..=1.5).contains(&mu) {
            return Err(SimError::BadFriction(mu));
        }
        self.road_mu = mu;
        Ok(())
    }

    /// The last action applied (clamped).
    pub fn last_action(&self) -> Action {
        self.last_action
    }

    /// Current road-wheel angle (rad, left positive).
    pub fn steer_angle_rad(&self) -> f64 {
        self.tyres.steer_angle_rad()
    }

    /// The ego state as the car's own sensors report it.
    pub fn ego_state(&self) -> EgoState {
        self.ego.state(&self.data)
    }

    /// Bodies in a penetrating contact with the ego's body after the last step.
    pub fn bodies_touching_ego(&self) -> Vec<usize> {
        let ids = self.model().geom_bodyid();
        let ego = self.ego.body;
        let body = |g: i32| {
            usize::try_from(g)
                .ok()
                .and_then(|g| ids.get(g))
                .map(|&b| b as usize)
        };
        self.data
            .contact()
            .iter()
            .filter(|c| c.dist <= 0.0)
            .filter_map(|c| match (body(c.geom[0]), body(c.geom[1])) {
                (Some(b1), Some(b2)) if b1 == ego && b2 != ego => Some(b2),
                (Some(b1), Some(b2)) if b2 == ego && b1 != ego => Some(b1),
                _ => None,
            })
            .collect()
    }

    /// Places the ego car at a pose, standing still (a test-rig and episode-start operation).
    pub fn place_ego(&mut self, x_m: f64, y_m: f64, yaw_rad: f64) {
        let q = self.ego.qpos;
        let d = self.ego.dof;
        {
            let qpos = self.data.qpos_mut();
            qpos[q[0]] = x_m;
            qpos[q[1]] = y_m;
            qpos[q[2]] = yaw_rad;
        }
        let qvel = self.data.qvel_mut();
        for i in d {
            qvel[i] = 0.0;
        }
        self.tyres.reset();
        self.data.forward();
    }

    /// Sets the ego car rolling straight ahead at `speed_mps` (a test-rig initial condition).
    pub fn set_ego_speed(&mut self, speed_mps: f64) {
        let yaw = self.data.qpos()[self.ego.qpos[2]];
        let d = self.ego.dof;
        let qvel = self.data.qvel_mut();
        qvel[d[0]] = speed_mps * yaw.cos();
        qvel[d[1]] = speed_mps * yaw.sin();
        qvel[d[2]] = 0.0;
        self.data.forward();
    }

    /// One physics step under `action`.
    ///
    /// # Errors
    /// [`SimError::Diverged`] when the state is no longer finite; the caller should end the
    /// episode (results so far stay valid).
    pub fn step(&mut self, action: Action) -> Result<(), SimError> {
        let action = action.clamped();
        self.last_action = action;
        let (vx, vy, r) = self.ego.body_velocity(&self.data);
        let dt = self.timestep_s();
        let forces = self.tyres.step(action, vx, vy, r, self.road_mu, dt);
        let a = self.ego.actuators;
        {
            let ctrl = self.data.ctrl_mut();
            ctrl[a[0]] = forces.front_long_n;
            ctrl[a[1]] = forces.front_lat_n;
            ctrl[a[2]] = forces.rear_long_n;
            ctrl[a[3]] = forces.rear_lat_n;
        }
        let warnings_before = self.instability_warnings();
        self.data.step();
        self.steps += 1;
        self.check_finite(warnings_before)
    }

    /// MuJoCo's count of bad-position, bad-velocity and bad-acceleration warnings: each one
    /// means MuJoCo found a non-finite or huge value and reset the state.
    fn instability_warnings(&self) -> i64 {
        let w = self.data.warning();
        [
            MjtWarning::mjWARN_BADQPOS,
            MjtWarning::mjWARN_BADQVEL,
            MjtWarning::mjWARN_BADQACC,
            MjtWarning::mjWARN_BADCTRL,
        ]
        .iter()
        .map(|k| i64::from(w[*k as usize].number))
        .sum()
    }

    /// Steps for `duration_s` of simulated time under a constant action.
    ///
    /// # Errors
    /// See [`Simulation::step`].
    pub fn step_for(&mut self, action: Action, duration_s: f64) -> Result<(), SimError> {
        let n = (duration_s / self.timestep_s()).round().max(0.0) as u64;
        for _ in 0..n {
            self.step(action)?;
        }
        Ok(())
    }

    fn check_finite(&self, warnings_before: i64) -> Result<(), SimError> {
        let time_s = self.data.time();
        if self.instability_warnings() > warnings_before {
            return Err(SimError::Diverged {
                time_s,
                what: "MuJoCo found a non-finite or unstable state (or control) and reset the simulation".into(),
            });
        }
        if let Some(i) = self.data.qpos().iter().position(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                time_s,
                what: format!("qpos[{i}] is not finite"),
            });
        }
        if let Some(i) = self.data.qvel().iter().position(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                time_s,
                what: format!("qvel[{i}] is not finite"),
            });
        }
        Ok(())
    }

    /// A SHA-256 fingerprint of the full physical state (time, qpos, qvel, act, mocap poses,
    /// and the steering angle), bit for bit.
    pub fn state_digest(&self) -> String {
        let mut h = Sha256::new();
        h.update(self.data.time().to_le_bytes());
        for v in self
            .data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .chain(self.data.act())
        {
            h.update(v.to_le_bytes());
        }
        for p in self.data.mocap_pos() {
            for v in p {
                h.update(v.to_le_bytes());
            }
        }
        h.update(self.tyres.steer_angle_rad().to_le_bytes());
        hex(&h.finalize())
    }
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
