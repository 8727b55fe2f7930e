//! Waiting for a context's draws without holding the process's GL lock
//! (`egl_context::gl_calls`): the draws are fenced and flushed under the lock, the wait on the
//! fence is made without it, and the fence is freed under it again with the read-back. A
//! client wait without `GL_SYNC_FLUSH_COMMANDS_BIT` only waits on the sync object: it bins
//! nothing and maps nothing, so it cannot meet another context's walk over the scenes.

use glow::HasContext;

use super::RenderError;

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

    /// Waits until the fenced draws are done; made without the GL lock.
    ///
    /// # Safety
    /// `gl` is the context current on this thread, the one that made the fence.
    ///
    /// # Errors
    /// [`RenderError::Context`] when the wait fails.
    pub(super) unsafe fn wait(&self, gl: &glow::Context) -> Result<(), RenderError> {
        loop {
            // SAFETY: the caller's contract; the fence is alive until `delete`.
            match unsafe { gl.client_wait_sync(self.0, 0, i32::MAX) } {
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

    /// Frees the fence.
    ///
    /// # Safety
    /// As for [`Issued::fence`].
    pub(super) unsafe fn delete(self, gl: &glow::Context) {
        // SAFETY: the caller's contract; the fence is deleted once, here.
        unsafe { gl.delete_sync(self.0) };
    }
}
