//! Several cameras drawn at once: with MuJoCo's renderer one GL context per camera, each on a
//! thread of its own; with the renderer of its own, one context for them all (below).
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
//! The renderer of its own needs no thread per camera for that overlap: one context draws
//! every camera into a framebuffer of its own, one after another without waiting, and then
//! reads them back (llvmpipe fills one camera's pixels while the next bins). So it gets one
//! lane that holds all the cameras' scenes, and its shaders are compiled, and its static
//! batch built and held, once instead of once per camera: that was about 0.4 s of every
//! episode's start per extra context here.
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

/// Draws handed to a lane's thread (one per scene, each updated for its camera), and what
/// comes back.
struct Job {
    /// The lane's slot each scene belongs in.
    slots: Vec<usize>,
    views: Vec<SceneView>,
    passes: Passes,
}

struct Done {
    slots: Vec<usize>,
    views: Vec<SceneView>,
    frames: Vec<Result<CameraFrame, RenderError>>,
}

/// One thread with its GL context, and the scenes it draws while the caller does not hold
/// them: one for MuJoCo's renderer, every camera's for the renderer of its own.
struct Lane {
    /// The scenes by slot (the n-th camera of a batch the lane draws uses slot n); `None`
    /// while the thread holds it, or after the thread stopped with it.
    views: Vec<Option<SceneView>>,
    jobs: Option<Sender<Job>>,
    done: Receiver<Done>,
    thread: Option<JoinHandle<()>>,
}

/// Renders up to `lanes` cameras at once; see the module doc.
pub struct ParallelRenderer {
    lanes: Vec<Lane>,
    /// Cameras drawn at once: the scenes of all the lanes.
    at_once: usize,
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
        let at_once = lanes.max(1);
        // The renderer of its own overlaps its cameras in one context (module doc).
        let (threads, per_thread) = if config.renderer.draws_cameras_in_one_context() {
            (1, at_once)
        } else {
            (at_once, 1)
        };
        let mut out = Self {
            lanes: Vec::new(),
            at_once,
            config,
            objects: Arc::clone(&objects),
            device: String::new(),
            triangles: TriangleTable::new(&render_model, &objects),
            last_triangles: ClassTriangles::default(),
        };
        for index in 0..threads {
            let views = (0..per_thread)
                .map(|_| SceneView::new(&render_model, config, fog))
                .collect();
            let (lane, device) =
                start_lane(index, Arc::clone(&render_model), config, &objects, views)?;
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

    /// How many cameras are drawn at once (with the renderer of its own, by one thread).
    pub fn lanes(&self) -> usize {
        self.at_once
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
        for batch in cameras.chunks(self.at_once) {
            // Scenes are updated here, one after another; their draws run at once.
            let mut rest = batch;
            let mut sent = Vec::with_capacity(self.lanes.len());
            for lane in &mut self.lanes {
                let (mine, later) = rest.split_at(lane.views.len().min(rest.len()));
                rest = later;
                sent.push(lane.send(data, mine, passes, &self.triangles));
            }
            for (lane, sent) in self.lanes.iter_mut().zip(sent) {
                self.last_triangles.add(&sent.triangles);
                let mut frames = match lane.receive(sent.handed_over()) {
                    Ok(frames) => frames.into_iter(),
                    Err(e) => {
                        // The lane stopped: every camera handed to it has its error.
                        let detail = e.to_string();
                        out.extend(
                            (sent.results.into_iter())
                                .map(|r| r.and_then(|()| Err(context_error(&detail)))),
                        );
                        continue;
                    }
                };
                for result in sent.results {
                    out.push(result.and_then(|()| {
                        frames
                            .next()
                            .unwrap_or_else(|| Err(context_error("a camera's frame is missing")))
                    }));
                }
            }
        }
        out
    }
}

/// What [`Lane::send`] handed over: per camera, `Ok` if its scene went to the thread (its
/// frame comes back in order) or the error that kept it back.
struct Sent {
    results: Vec<Result<(), RenderError>>,
    triangles: ClassTriangles,
}

impl Sent {
    /// How many scenes the thread holds, so how many frames come back.
    fn handed_over(&self) -> usize {
        self.results.iter().filter(|r| r.is_ok()).count()
    }
}

impl Lane {
    /// Updates one of this lane's scenes for each of `cameras` and hands those that updated
    /// to the lane's thread.
    fn send<M: ModelType>(
        &mut self,
        data: &mut MjData<M>,
        cameras: &[usize],
        passes: Passes,
        triangles: &TriangleTable,
    ) -> Sent {
        let mut sent = Sent {
            results: Vec::with_capacity(cameras.len()),
            triangles: ClassTriangles::default(),
        };
        let (mut slots, mut views) = (Vec::new(), Vec::new());
        for (slot, &camera) in cameras.iter().enumerate() {
            let Some(mut view) = self.views[slot].take() else {
                sent.results.push(Err(stopped()));
                continue;
            };
            match view.update(data, camera) {
                Ok(()) => {
                    sent.triangles.add(&triangles.count(view.geoms()));
                    slots.push(slot);
                    views.push(view);
                    sent.results.push(Ok(()));
                }
                Err(e) => {
                    self.views[slot] = Some(view);
                    sent.results.push(Err(e));
                }
            }
        }
        if views.is_empty() {
            return sent;
        }
        let job = Job {
            slots,
            views,
            passes,
        };
        match self.jobs.as_ref() {
            Some(jobs) if jobs.send(job).is_ok() => {}
            _ => {
                // The thread is gone (the scenes with it): those cameras fail.
                for r in sent.results.iter_mut().filter(|r| r.is_ok()) {
                    *r = Err(stopped());
                }
            }
        }
        sent
    }

    /// Waits for the lane's thread to finish the `expected` draws handed to it (none: nothing
    /// to wait for), and takes their scenes back.
    fn receive(
        &mut self,
        expected: usize,
    ) -> Result<Vec<Result<CameraFrame, RenderError>>, RenderError> {
        if expected == 0 {
            return Ok(Vec::new());
        }
        let done = self
            .done
            .recv()
            .map_err(|_| context_error("the camera's render thread stopped mid-draw"))?;
        for (slot, view) in done.slots.into_iter().zip(done.views) {
            self.views[slot] = Some(view);
        }
        Ok(done.frames)
    }
}

/// Starts lane `index`'s thread, which opens its GL context and waits for draws of `view`;
/// returns the lane and the context's device once the context is open.
fn start_lane(
    index: usize,
    render_model: Arc<MjModel>,
    config: RenderConfig,
    objects: &Arc<ObjectTable>,
    views: Vec<SceneView>,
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
                let frames = target.draw_all(&mut job.views, &objects, job.passes);
                if done_tx
                    .send(Done {
                        slots: job.slots,
                        views: job.views,
                        frames,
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
            views: views.into_iter().map(Some).collect(),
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
