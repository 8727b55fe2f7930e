//! The offscreen framebuffer of the renderer of its own: colour (RGBA8), object id (R32I)
//! and a 24-bit depth buffer with stencil, written by one pass and read back into a
//! [`CameraFrame`] (rows flipped to top first; depth in metres along the optical axis).

use glow::HasContext;

use crate::render::RenderError;
use crate::render::frame::{CameraFrame, Passes};

/// The framebuffer and its three attachments.
pub(super) struct Framebuffer {
    fbo: glow::Framebuffer,
    width: i32,
    height: i32,
    rgba: Vec<u8>,
    ids: Vec<u8>,
    depth: Vec<u8>,
}

fn context_error(detail: String) -> RenderError {
    RenderError::Context { detail }
}

impl Framebuffer {
    /// A framebuffer of `width` × `height`, bound for drawing, both colour outputs enabled.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn new(
        gl: &glow::Context,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        let (w, h) = (width as i32, height as i32);
        unsafe {
            let fbo = gl.create_framebuffer().map_err(context_error)?;
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(fbo));
            for (format, attachment) in [
                (glow::RGBA8, glow::COLOR_ATTACHMENT0),
                (glow::R32I, glow::COLOR_ATTACHMENT1),
                (glow::DEPTH24_STENCIL8, glow::DEPTH_STENCIL_ATTACHMENT),
            ] {
                let rb = gl.create_renderbuffer().map_err(context_error)?;
                gl.bind_renderbuffer(glow::RENDERBUFFER, Some(rb));
                gl.renderbuffer_storage(glow::RENDERBUFFER, format, w, h);
                gl.framebuffer_renderbuffer(
                    glow::FRAMEBUFFER,
                    attachment,
                    glow::RENDERBUFFER,
                    Some(rb),
                );
            }
            let status = gl.check_framebuffer_status(glow::FRAMEBUFFER);
            if status != glow::FRAMEBUFFER_COMPLETE {
                return Err(context_error(format!(
                    "the renderer's framebuffer is incomplete (status {status:#x})"
                )));
            }
            gl.draw_buffers(&[glow::COLOR_ATTACHMENT0, glow::COLOR_ATTACHMENT1]);
            gl.viewport(0, 0, w, h);
            let pixels = (width * height) as usize;
            Ok(Self {
                fbo,
                width: w,
                height: h,
                rgba: vec![0; pixels * 4],
                ids: vec![0; pixels * 4],
                depth: vec![0; pixels * 4],
            })
        }
    }

    /// Width and height (px).
    pub(super) fn size(&self) -> (i32, i32) {
        (self.width, self.height)
    }

    /// Clears colour to black, ids to −1 (sky) and depth to 0 (the far end of reversed depth).
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn clear(&self, gl: &glow::Context) {
        unsafe {
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(self.fbo));
            gl.viewport(0, 0, self.width, self.height);
            gl.depth_mask(true);
            gl.color_mask(true, true, true, true);
            gl.clear_buffer_f32_slice(glow::COLOR, 0, &[0.0, 0.0, 0.0, 0.0]);
            gl.clear_buffer_i32_slice(glow::COLOR, 1, &[-1, 0, 0, 0]);
            gl.clear_buffer_f32_slice(glow::DEPTH, 0, &[0.0]);
        }
    }

    /// Reads back the images `passes` asks for into this framebuffer's buffers (the GL part
    /// of a read-back; [`Framebuffer::frame`] turns them into a frame without GL).
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread, with this framebuffer drawn.
    pub(super) unsafe fn read(&mut self, gl: &glow::Context, passes: Passes) {
        let (width, height) = (self.width, self.height);
        // SAFETY: the caller's contract; `into` holds a whole image of that format.
        let read = |gl: &glow::Context, format, kind, into: &mut Vec<u8>| unsafe {
            gl.read_pixels(
                0,
                0,
                width,
                height,
                format,
                kind,
                glow::PixelPackData::Slice(Some(into)),
            );
        };
        unsafe {
            gl.bind_framebuffer(glow::READ_FRAMEBUFFER, Some(self.fbo));
            gl.pixel_store_i32(glow::PACK_ALIGNMENT, 1);
            if passes.rgb {
                gl.read_buffer(glow::COLOR_ATTACHMENT0);
                read(gl, glow::RGBA, glow::UNSIGNED_BYTE, &mut self.rgba);
            }
            if passes.segmentation {
                gl.read_buffer(glow::COLOR_ATTACHMENT1);
                read(gl, glow::RED_INTEGER, glow::INT, &mut self.ids);
            }
            if passes.depth {
                read(gl, glow::DEPTH_COMPONENT, glow::FLOAT, &mut self.depth);
            }
            gl.bind_framebuffer(glow::READ_FRAMEBUFFER, None);
        }
    }

    /// The images [`Framebuffer::read`] read back, top row first: RGB, the object id as the
    /// segmentation value, and depth in metres along the axis, converted with the clip range
    /// `near_m`..`far_m`.
    pub(super) fn frame(&self, passes: Passes, near_m: f32, far_m: f32) -> CameraFrame {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut frame = CameraFrame {
            width: self.width as u32,
            height: self.height as u32,
            ..CameraFrame::default()
        };
        if w == 0 || h == 0 {
            return frame;
        }
        if passes.rgb {
            frame.rgb = top_row_first(&self.rgba, w, h, |px| [px[0], px[1], px[2]]);
        }
        if passes.segmentation {
            frame.segmentation = top_row_first(&self.ids, w, h, |px| [i32::from_ne_bytes(px)]);
        }
        if passes.depth {
            let k = 1.0 - near_m / far_m;
            frame.depth_m = top_row_first(&self.depth, w, h, |px| {
                // Reversed depth (1 at the near plane); MuJoCo's read-back gives 1 − this,
                // which the same conversion as its renderer's turns to metres.
                let d = 1.0 - f32::from_ne_bytes(px);
                [near_m / (1.0 - d * k)]
            });
        }
        frame
    }

    /// Frees the framebuffer (its renderbuffers go with the context).
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn delete(&self, gl: &glow::Context) {
        unsafe { gl.delete_framebuffer(self.fbo) };
    }
}

/// A four-byte pixel of a read-back (`chunks_exact(4)` gives exactly four).
#[inline]
fn pixel(px: &[u8]) -> [u8; 4] {
    [px[0], px[1], px[2], px[3]]
}

/// A read-back image (`w` × `h` pixels of four bytes, bottom row first, as GL gives it) top
/// row first, each pixel turned into `N` values by `convert`. The image is written into its
/// full size row by row, so that the copies are plain loops over fixed-size chunks (a push
/// per pixel was 3 % of a frame's samples).
fn top_row_first<T: Copy + Default, const N: usize>(
    read_back: &[u8],
    w: usize,
    h: usize,
    convert: impl Fn([u8; 4]) -> [T; N],
) -> Vec<T> {
    let mut out = vec![T::default(); w * h * N];
    for (row_out, row) in out
        .chunks_exact_mut(w * N)
        .zip(read_back.chunks_exact(w * 4).rev())
    {
        for (o, px) in row_out.chunks_exact_mut(N).zip(row.chunks_exact(4)) {
            o.copy_from_slice(&convert(pixel(px)));
        }
    }
    out
}
