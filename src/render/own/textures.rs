//! The model's textures as MuJoCo's classic renderer uploads them (`mjr_uploadTexture`):
//! 2D textures repeating, trilinear, in sRGB where the model says so; the first skybox as a
//! cube map (one image for all six faces when square, else six stacked faces +X, −X, +Y,
//! −Y, +Z, −Z).

use std::collections::BTreeMap;

use glow::HasContext;
use mujoco_rs::prelude::*;

use crate::render::RenderError;

fn context_error(detail: String) -> RenderError {
    RenderError::Context { detail }
}

/// The uploaded textures.
pub(super) struct Textures {
    flat: BTreeMap<usize, glow::Texture>,
    /// The first skybox texture, as a cube map.
    pub(super) sky: Option<glow::Texture>,
}

/// A texture's pixels as RGB or RGBA bytes, and its size.
fn pixels(model: &MjModel, tex: usize) -> Option<(&[u8], i32, i32, i32)> {
    let adr = usize::try_from(*model.tex_adr().get(tex)?).ok()?;
    let (w, h) = (*model.tex_width().get(tex)?, *model.tex_height().get(tex)?);
    let channels = *model.tex_nchannel().get(tex)?;
    let len = (w as usize) * (h as usize) * (channels as usize);
    let data = model.tex_data().get(adr..adr + len)?;
    Some((data, w, h, channels))
}

impl Textures {
    /// Uploads every 2D texture and the first skybox of `model`.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn new(gl: &glow::Context, model: &MjModel) -> Result<Self, RenderError> {
        let mut flat = BTreeMap::new();
        let mut sky = None;
        for tex in 0..model.ntex() as usize {
            let Some((data, w, h, channels)) = pixels(model, tex) else {
                continue;
            };
            let srgb = model.tex_colorspace().get(tex) == Some(&MjtColorSpace::mjCOLORSPACE_SRGB);
            let (format, internal) = match (channels, srgb) {
                (3, false) => (glow::RGB, glow::RGB8),
                (3, true) => (glow::RGB, glow::SRGB8),
                (4, false) => (glow::RGBA, glow::RGBA8),
                (4, true) => (glow::RGBA, glow::SRGB8_ALPHA8),
                _ => continue,
            };
            let kind = model.tex_type().get(tex).copied();
            unsafe {
                gl.pixel_store_i32(glow::UNPACK_ALIGNMENT, 1);
                if kind == Some(MjtTexture::mjTEXTURE_2D) {
                    let t = gl.create_texture().map_err(context_error)?;
                    gl.active_texture(glow::TEXTURE1);
                    gl.bind_texture(glow::TEXTURE_2D, Some(t));
                    gl.tex_image_2d(
                        glow::TEXTURE_2D,
                        0,
                        internal as i32,
                        w,
                        h,
                        0,
                        format,
                        glow::UNSIGNED_BYTE,
                        glow::PixelUnpackData::Slice(Some(data)),
                    );
                    set_filters(gl, glow::TEXTURE_2D, glow::REPEAT);
                    flat.insert(tex, t);
                } else if kind == Some(MjtTexture::mjTEXTURE_SKYBOX)
                    && sky.is_none()
                    && channels == 3
                {
                    let t = gl.create_texture().map_err(context_error)?;
                    gl.active_texture(glow::TEXTURE2);
                    gl.bind_texture(glow::TEXTURE_CUBE_MAP, Some(t));
                    let face_len = (w * w * 3) as usize;
                    for face in 0..6 {
                        let image = if w == h {
                            data
                        } else {
                            data.get(face * face_len..(face + 1) * face_len)
                                .unwrap_or(data)
                        };
                        gl.tex_image_2d(
                            glow::TEXTURE_CUBE_MAP_POSITIVE_X + face as u32,
                            0,
                            glow::RGB8 as i32,
                            w,
                            w,
                            0,
                            glow::RGB,
                            glow::UNSIGNED_BYTE,
                            glow::PixelUnpackData::Slice(Some(&image[..face_len.min(image.len())])),
                        );
                    }
                    set_filters(gl, glow::TEXTURE_CUBE_MAP, glow::CLAMP_TO_EDGE);
                    gl.enable(glow::TEXTURE_CUBE_MAP_SEAMLESS);
                    sky = Some(t);
                }
            }
        }
        Ok(Self { flat, sky })
    }

    /// A 2D texture by model texture id.
    pub(super) fn flat(&self, tex: usize) -> Option<glow::Texture> {
        self.flat.get(&tex).copied()
    }

    /// Frees the textures.
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn delete(&self, gl: &glow::Context) {
        for t in self.flat.values().chain(&self.sky) {
            unsafe { gl.delete_texture(*t) };
        }
    }
}

/// Trilinear filtering with mipmaps, and the wrap mode, for the bound texture.
unsafe fn set_filters(gl: &glow::Context, target: u32, wrap: u32) {
    unsafe {
        gl.generate_mipmap(target);
        gl.tex_parameter_i32(target, glow::TEXTURE_MAG_FILTER, glow::LINEAR as i32);
        gl.tex_parameter_i32(
            target,
            glow::TEXTURE_MIN_FILTER,
            glow::LINEAR_MIPMAP_LINEAR as i32,
        );
        for p in [
            glow::TEXTURE_WRAP_S,
            glow::TEXTURE_WRAP_T,
            glow::TEXTURE_WRAP_R,
        ] {
            gl.tex_parameter_i32(target, p, wrap as i32);
        }
    }
}
