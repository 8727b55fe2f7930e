//! Waiting for a context's draws without holding the process's GL lock
//! (`egl_context::gl_calls`): the draws are fenced and flushed under the lock, the wait on the
//! fence is made without it, and the fence is freed under it again with the read-back. A
//! client wait without `GL_SYNC_FLUSH_COMMANDS_BIT` only waits on the sync object: it bins
//! nothing and maps nothing, so it cannot meet another context's walk over the scenes.

use std::sync::MutexGuard;

use glow::HasContext;

use super::RenderError;
use super::egl_context;

/// Draws fenced and flushed, not yet known to be done.
#[derive(Debug)]
pub(super) struct Issued(glow::Fence);

impl Issued {
    /// Fences the commands issued so far and flushes them to the rasteriser.
    ///
    /// # Safety
    /// `gl` is the context current on this thread, and `egl_context::gl_calls` is held.
    ///
    /// # Errors
    /// [`RenderError::Context`] when the driver gives no fence.
    pub(super) unsafe fn fence(gl: &glow::Context) -> Result<Self, RenderError> {
        // SAFETY: the caller's contract.
        let fence = unsafe { gl.fence_sync(glow::SYNC_GPU_COMMANDS_COMPLETE, 0) }.map_err(|e| {
            RenderError::Context {
                detail: format!("no GL fence for the draws: {e}"),
            }
        })?;
        // SAFETY: as above; a client wait without the flush bit needs the commands flushed.
        unsafe { gl.flush() };
        Ok(Self(fence))
    }

    /// Waits until the fenced draws are done without the GL lock, then takes the lock, frees
    /// the fence and hands the lock back for the read-back that follows.
    ///
    /// # Safety
    /// `gl` is the context current on this thread, the one that made the fence, and this
    /// thread does not hold `egl_context::gl_calls`.
    ///
    /// # Errors
    /// [`RenderError::Context`] when the wait fails (the fence is freed all the same).
    pub(super) unsafe fn finish(
        self,
        gl: &glow::Context,
    ) -> Result<MutexGuard<'static, ()>, RenderError> {
        // SAFETY: the caller's contract; the fence is alive until deleted below.
        let waited = unsafe { wait(gl, self.0) };
        let gl_calls = egl_context::gl_calls();
        // SAFETY: as above, now with the GL lock held; the fence is deleted once, here.
        unsafe { gl.delete_sync(self.0) };
        waited.map(|()| gl_calls)
    }
}

/// Waits on `fence` with no flush: only the sync object is read.
///
/// # Safety
/// `gl` is the context current on this thread, the one that made `fence`.
unsafe fn wait(gl: &glow::Context, fence: glow::Fence) -> Result<(), RenderError> {
    loop {
        // SAFETY: the caller's contract.
        match unsafe { gl.client_wait_sync(fence, 0, i32::MAX) } {
            glow::ALREADY_SIGNALED | glow::CONDITION_SATISFIED => return Ok(()),
            glow::TIMEOUT_EXPIRED => continue,
            status => {
                return Err(RenderError::Context {
                    detail: format!("waiting for the draws failed (status {status:#x})"),
                });
            }
        }
    }
}
