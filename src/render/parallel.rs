//! Several cameras drawn at once: one GL context per camera, each on a thread of its own.
//!
//! On a software rasteriser (Mesa's llvmpipe) a draw is two halves: the calling thread walks
//! the scene and transforms its vertices (binning), then llvmpipe's threads fill the pixels
//! while the caller waits. One camera after another therefore keeps about one core busy. Here
//! the scenes are updated on the caller's thread, one camera after another (MuJoCo's
//! `mjv_updateScene` may use the model data's scratch stack, so it never runs twice at once),
//! and handed to the cameras' threads. Their GL calls still go one at a time (the process's GL
//! lock, `egl_context::gl_calls`: llvmpipe is not safe with contexts binning at once), but each
//! waits for its pixels without the lock, so one camera's pixels are filled while the next
//! one bins.
//!
//! The images are the ones [`CameraRenderer`](super::CameraRenderer) makes, bit for bit: each
//! camera's scene and context are the same as the sequential renderer's, and a draw reads
//! nothing another camera writes.

use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

use super::RenderError;
use super::draw_target::DrawTarget;
use super::frame::{CameraFrame, Passes};
use super::gl_target;
use super::objects::ObjectTable;
use super::preset::RenderConfig;
use super::scene_view::SceneView;
use super::triangles::{ClassTriangles, TriangleTable};

/// A draw handed to a camera's thread, and what comes back.
struct Job {
    view: SceneView,
    passes: Passes,
}

struct Done {
    view: SceneView,
    frame: Result<CameraFrame, RenderError>,
}

/// One camera's thread and the scene it draws while the caller does not hold it.
struct Lane {
    /// `None` while the thread holds it, or after the thread stopped with it.
    view: Option<SceneView>,
    jobs: Option<Sender<Job>>,
    done: Receiver<Done>,
    thread: Option<JoinHandle<()>>,
}

/// Renders up to `lanes` cameras at once; see the module doc.
pub struct ParallelRenderer {
    lanes: Vec<Lane>,
    config: RenderConfig,
    objects: Arc<ObjectTable>,
    device: String,
    triangles: TriangleTable,
    last_triangles: ClassTriangles,
}

impl std::fmt::Debug for ParallelRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParallelRenderer")
            .field("config", &self.config)
            .field("lanes", &self.lanes.len())
            .field("device", &self.device)
            .finish_non_exhaustive()
    }
}

impl Drop for ParallelRenderer {
    fn drop(&mut self) {
        // Closing a lane's job channel ends its thread, which frees its GL objects itself.
        for lane in &mut self.lanes {
            lane.jobs = None;
        }
        for lane in &mut self.lanes {
            if let Some(thread) = lane.thread.take()
                && thread.join().is_err()
            {
                log::warn!("a camera's render thread had panicked");
            }
        }
    }
}

impl ParallelRenderer {
    /// A renderer with `lanes` cameras' worth of GL contexts (at least one) for `model`.
    ///
    /// # Errors
    /// [`RenderError::BadResolution`] for a zero or oversized image, [`RenderError::NoEgl`]
    /// when a headless GL context cannot be opened, [`RenderError::Context`] when a thread
    /// cannot be started.
    pub fn new(model: &MjModel, config: RenderConfig, lanes: usize) -> Result<Self, RenderError> {
        gl_target::check_resolution(config)?;
        let render_model = Arc::new(gl_target::render_model(model, config));
        let fog = gl_target::wants_fog(model);
        let objects = Arc::new(ObjectTable::new(model));
        let mut out = Self {
            lanes: Vec::new(),
            config,
            objects: Arc::clone(&objects),
            device: String::new(),
            triangles: TriangleTable::new(&render_model, &objects),
            last_triangles: ClassTriangles::default(),
        };
        for index in 0..lanes.max(1) {
            let view = SceneView::new(&render_model, config, fog);
            let (lane, device) =
                start_lane(index, Arc::clone(&render_model), config, &objects, view)?;
            out.lanes.push(lane);
            out.device = device;
        }
        Ok(out)
    }

    /// The configuration.
    pub fn config(&self) -> RenderConfig {
        self.config
    }

    /// The objects segmentation indices refer to.
    pub fn objects(&self) -> &ObjectTable {
        &self.objects
    }

    /// The EGL device in use.
    pub fn device(&self) -> &str {
        &self.device
    }

    /// The triangles the last render set up in each pass, summed over its cameras, by class
    /// (see [`triangles`](super::triangles)).
    pub fn last_triangles(&self) -> ClassTriangles {
        self.last_triangles
    }

    /// How many cameras are drawn at once.
    pub fn lanes(&self) -> usize {
        self.lanes.len()
    }

    /// Renders each of `cameras` in the model's current state, up to [`lanes`](Self::lanes)
    /// at once; one result per camera, in order.
    ///
    /// # Errors
    /// A camera's [`RenderError`] is its own result; a lane whose thread has stopped answers
    /// [`RenderError::Context`] from then on.
    pub fn render<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        cameras: &[usize],
        passes: Passes,
    ) -> Vec<Result<CameraFrame, RenderError>> {
        let mut out = Vec::with_capacity(cameras.len());
        self.last_triangles = ClassTriangles::default();
        for batch in cameras.chunks(self.lanes.len()) {
            // Scenes are updated here, one after another; their draws run at once.
            let sent: Vec<Result<(), RenderError>> = self
                .lanes
                .iter_mut()
                .zip(batch)
                .map(|(lane, &camera)| {
                    let drawn = lane.send(data, camera, passes, &self.triangles)?;
                    self.last_triangles.add(&drawn);
                    Ok(())
                })
                .collect();
            for (lane, sent) in self.lanes.iter_mut().zip(sent) {
                out.push(sent.and_then(|()| lane.receive()));
            }
        }
        out
    }
}

impl Lane {
    /// Updates this lane's scene for `camera` and hands it to the lane's thread; returns the
    /// triangles the scene holds.
    fn send<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        camera: usize,
        passes: Passes,
        triangles: &TriangleTable,
    ) -> Result<ClassTriangles, RenderError> {
        let mut view = self.view.take().ok_or_else(stopped)?;
        if let Err(e) = view.update(data, camera) {
            self.view = Some(view);
            return Err(e);
        }
        let drawn = triangles.count(view.geoms());
        let jobs = self.jobs.as_ref().ok_or_else(stopped)?;
        jobs.send(Job { view, passes }).map_err(|_| stopped())?;
        Ok(drawn)
    }

    /// Waits for the lane's thread to finish its draw, and takes the scene back.
    fn receive(&mut self) -> Result<CameraFrame, RenderError> {
        let done = self
            .done
            .recv()
            .map_err(|_| context_error("the camera's render thread stopped mid-draw"))?;
        self.view = Some(done.view);
        done.frame
    }
}

/// Starts lane `index`'s thread, which opens its GL context and waits for draws of `view`;
/// returns the lane and the context's device once the context is open.
fn start_lane(
    index: usize,
    render_model: Arc<MjModel>,
    config: RenderConfig,
    objects: &Arc<ObjectTable>,
    view: SceneView,
) -> Result<(Lane, String), RenderError> {
    let (jobs, job_rx) = mpsc::channel::<Job>();
    let (done_tx, done) = mpsc::channel::<Done>();
    let (ready_tx, ready) = mpsc::channel::<Result<String, RenderError>>();
    let objects = Arc::clone(objects);
    let thread = std::thread::Builder::new()
        .name(format!("rco-camera-{index}"))
        .spawn(move || {
            let mut target = match DrawTarget::new(&render_model, config, &objects) {
                Ok(t) => t,
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            drop(render_model);
            if ready_tx.send(Ok(target.device().to_owned())).is_err() {
                return;
            }
            while let Ok(mut job) = job_rx.recv() {
                let frame = target.draw(&mut job.view, &objects, job.passes);
                if done_tx
                    .send(Done {
                        view: job.view,
                        frame,
                    })
                    .is_err()
                {
                    break;
                }
            }
        })
        .map_err(|e| context_error(&format!("starting a camera's render thread: {e}")))?;
    let device = ready
        .recv()
        .map_err(|_| context_error("a camera's render thread stopped while starting"))??;
    Ok((
        Lane {
            view: Some(view),
            jobs: Some(jobs),
            done,
            thread: Some(thread),
        },
        device,
    ))
}

/// A lane whose thread is gone.
fn stopped() -> RenderError {
    context_error("the camera's render thread has stopped")
}

fn context_error(detail: &str) -> RenderError {
    RenderError::Context {
        detail: detail.to_owned(),
    }
}
