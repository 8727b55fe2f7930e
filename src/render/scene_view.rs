//! One camera's view on the CPU side: MuJoCo's abstract scene (`MjvScene`) updated from the
//! model's state for a fixed camera, culled to the camera's frustum, and with far meshes
//! drawn as their coarse twins where the configuration allows ([`super::lod`]). It holds no
//! GL object, so it may be updated on one thread and drawn on another ([`super::parallel`]).

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

use super::RenderError;
use super::frustum::{Culled, cull_scene};
use super::lod::LevelsOfDetail;
use super::preset::{LodBudget, RenderConfig};

/// A camera's abstract scene and how it is culled.
pub(crate) struct SceneView {
    scene: MjvScene,
    option: MjvOption,
    /// Width over height of the image.
    aspect: f32,
    /// Whether the preset permits culling (not with shadows or reflections).
    culling_allowed: bool,
    /// Drop geoms outside the camera's frustum before drawing.
    frustum_culling: bool,
    /// Geoms the last update culled.
    culled: Culled,
    /// The model's meshes with coarse twins.
    lod: LevelsOfDetail,
    /// How far a twin may move an outline; `None`: twins are not used.
    lod_budget: Option<LodBudget>,
    /// Image size (px), which the twins' choice depends on.
    size: [u32; 2],
    /// Geoms the last update drew as their twins.
    coarsened: usize,
}

impl SceneView {
    /// A scene for `render_model` (the model as the renderer draws it), with the preset's
    /// shadows, reflections and the world's fog.
    pub(crate) fn new(render_model: &MjModel, config: RenderConfig, fog: bool) -> Self {
        let mut scene = MjvScene::new(render_model, render_model.ngeom() as usize + 100);
        // SAFETY: only render flags are written, indices in range.
        unsafe {
            let flags = &mut scene.ffi_mut().flags;
            flags[MjtRndFlag::mjRND_SHADOW as usize] = config.preset.shadows() as u8;
            flags[MjtRndFlag::mjRND_REFLECTION as usize] = config.preset.reflections() as u8;
            flags[MjtRndFlag::mjRND_SKYBOX as usize] = 1;
            flags[MjtRndFlag::mjRND_FOG as usize] = fog as u8;
            flags[MjtRndFlag::mjRND_HAZE as usize] = fog as u8;
        }
        Self {
            scene,
            option: MjvOption {
                sitegroup: [0; 6],
                ..MjvOption::default()
            },
            aspect: config.width as f32 / config.height as f32,
            culling_allowed: config.preset.culls_to_frustum(),
            frustum_culling: config.preset.culls_to_frustum(),
            culled: Culled::default(),
            lod: LevelsOfDetail::of_model(render_model),
            lod_budget: config.lod,
            size: [config.width, config.height],
            coarsened: 0,
        }
    }

    /// Turns culling on or off (it stays off where the preset does not permit it).
    pub(crate) fn set_frustum_culling(&mut self, on: bool) {
        self.frustum_culling = on && self.culling_allowed;
    }

    /// What the last update culled.
    pub(crate) fn culled(&self) -> Culled {
        self.culled
    }

    /// How many geoms the last update drew as their coarse twins.
    pub(crate) fn coarsened(&self) -> usize {
        self.coarsened
    }

    /// Updates the scene for camera `camera_id` of the model in its current state, and culls it.
    ///
    /// # Errors
    /// [`RenderError::NoSuchCamera`] when the camera id is out of range.
    pub(crate) fn update<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        camera_id: usize,
    ) -> Result<(), RenderError> {
        let ncam = data.model().ncam() as usize;
        if camera_id >= ncam {
            return Err(RenderError::NoSuchCamera {
                id: camera_id,
                count: ncam,
            });
        }
        let mut camera = MjvCamera::new_fixed(camera_id);
        self.scene
            .update(data, &self.option, &MjvPerturb::default(), &mut camera);
        self.culled = if self.frustum_culling {
            // SAFETY: the scene was just updated; only its geom list is filtered.
            unsafe { cull_scene(self.scene.ffi_mut(), self.aspect) }
        } else {
            Culled::default()
        };
        self.coarsened = match self.lod_budget {
            Some(budget) => {
                // SAFETY: the scene was just updated; only its geoms' mesh ids are changed.
                unsafe { self.lod.apply(self.scene.ffi_mut(), self.size, budget.px()) }
            }
            _ => 0,
        };
        Ok(())
    }

    /// The scene, for reading.
    pub(crate) fn scene(&self) -> &MjvScene {
        &self.scene
    }

    /// The scene, for drawing.
    pub(crate) fn scene_mut(&mut self) -> &mut MjvScene {
        &mut self.scene
    }

    /// The scene's geoms (what segmentation colours index).
    pub(crate) fn geoms(&self) -> &[MjvGeom] {
        self.scene.geoms()
    }

    /// Switches MuJoCo's segmentation colouring on or off for the next draw.
    pub(crate) fn set_segmentation(&mut self, on: bool) {
        // SAFETY: only render flags are written, indices in range.
        unsafe {
            let flags = &mut self.scene.ffi_mut().flags;
            flags[MjtRndFlag::mjRND_SEGMENT as usize] = on as u8;
            flags[MjtRndFlag::mjRND_IDCOLOR as usize] = on as u8;
        }
    }
}
