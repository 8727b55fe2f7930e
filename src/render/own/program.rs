//! The renderer's shader programs: OpenGL's fixed-function lighting as MuJoCo sets it up
//! (per-vertex, local viewer, colour material for ambient and diffuse, MuJoCo's emission,
//! specular and shininess), linear fog on the eye depth, an optional 2D texture (modulate)
//! or the skybox's cube texture, and two outputs at once: the colour and the object id.

use glow::HasContext;

use crate::render::RenderError;

/// The most lights drawn, as OpenGL's fixed pipeline (`GL_MAX_LIGHTS`).
pub(super) const MAX_LIGHTS: usize = 8;

/// How a draw colours its fragments: each is a program of its own, with only the
/// interpolated values it needs (on a software rasteriser each costs per triangle and pixel).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Mode {
    /// Lit by the scene's lights.
    Lit = 0,
    /// Lit, times a 2D texture (the ground's checker).
    LitTextured = 1,
    /// The skybox: white times the cube texture, unlit.
    Sky = 2,
    /// Unlit vertex colour (MuJoCo's haze).
    Unlit = 3,
}

impl Mode {
    /// Every mode, in index order.
    pub(super) const ALL: [Mode; 4] = [Mode::Lit, Mode::LitTextured, Mode::Sky, Mode::Unlit];
}

/// The kind of one light the program is built for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum LightKind {
    /// From a direction, no falloff.
    Directional,
    /// From a point, in a cone, with attenuation.
    Spot,
    /// A spot light the program leaves out (its slot in the light arrays kept): drawn for
    /// the static geoms that lie wholly outside every spot light's cone, where such a light
    /// adds exactly nothing.
    Off,
}

const VERTEX_HEAD: &str = r#"#version 330
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in float a_slot;
layout(location = 4) in vec4 a_colour;

uniform mat4 u_view_proj;
uniform mat4 u_model;
uniform mat3 u_normal_mat;
uniform int u_slot;
uniform vec4 u_rgba;
uniform vec4 u_props;
uniform vec3 u_eye;
uniform vec3 u_forward;
uniform vec4 u_tex_s;
uniform vec4 u_tex_t;
uniform sampler2D u_materials;
uniform vec4 u_light_pos[8];
uniform vec3 u_light_dir[8];
uniform vec3 u_light_ambient[8];
uniform vec3 u_light_diffuse[8];
uniform vec3 u_light_specular[8];
uniform vec3 u_light_att[8];
uniform vec2 u_light_spot[8];
uniform vec3 u_global_ambient;

out vec4 v_colour;
out float v_fog;
#ifdef TEXTURED
out vec2 v_uv;
#endif
#ifdef SKY
out vec3 v_sky;
#endif
#ifdef LIT
flat out int v_object;
#endif

vec4 material(int slot, int k) {
    return texelFetch(u_materials, ivec2((slot % 1024) * 2 + k, slot / 1024), 0);
}

vec3 shade(int i, vec3 vp, float att_spot, vec3 n, vec3 to_eye, vec3 rgb, vec4 props) {
    float ndl = max(dot(n, vp), 0.0);
    vec3 term = rgb * u_light_ambient[i] + ndl * rgb * u_light_diffuse[i];
    if (ndl > 0.0) {
        float ndh = max(dot(n, normalize(vp + to_eye)), 0.0);
        float s = props.z > 0.0 ? pow(ndh, props.z) : 1.0;
        term += s * props.y * u_light_specular[i];
    }
    return att_spot * term;
}

vec3 directional(int i, vec3 n, vec3 to_eye, vec3 rgb, vec4 props) {
    return shade(i, normalize(u_light_pos[i].xyz), 1.0, n, to_eye, rgb, props);
}

vec3 spot(int i, vec3 world, vec3 n, vec3 to_eye, vec3 rgb, vec4 props) {
    vec3 d = u_light_pos[i].xyz - world;
    float dist = length(d);
    vec3 vp = d / dist;
    vec3 k = u_light_att[i];
    float att = 1.0 / (k.x + k.y * dist + k.z * dist * dist);
    float cs = dot(-vp, normalize(u_light_dir[i]));
    float cone = u_light_spot[i].x > -1.0
        ? (cs >= u_light_spot[i].x ? pow(max(cs, 0.0), u_light_spot[i].y) : 0.0)
        : 1.0;
    return shade(i, vp, att * cone, n, to_eye, rgb, props);
}

void main() {
    vec4 world = u_model * vec4(a_pos, 1.0);
    gl_Position = u_view_proj * world;
    v_fog = abs(dot(world.xyz - u_eye, u_forward));
#ifdef TEXTURED
    v_uv = vec2(dot(u_tex_s, vec4(a_pos, 1.0)), dot(u_tex_t, vec4(a_pos, 1.0)));
#endif
#ifdef SKY
    v_sky = vec3(a_pos.x, a_pos.z, -a_pos.y);
    v_colour = vec4(1.0);
}
#endif
#ifdef UNLIT
    v_colour = a_colour;
}
#endif
#ifdef LIT
    vec4 rgba;
    vec4 props;
    if (u_slot >= 0) {
        rgba = u_rgba;
        props = u_props;
    } else {
        int slot = int(a_slot + 0.5);
        rgba = material(slot, 0);
        props = material(slot, 1);
    }
    v_object = int(props.w + 0.5) - 1;
    vec3 n = normalize(u_normal_mat * a_normal);
    vec3 to_eye = normalize(u_eye - world.xyz);
    vec3 c = props.x * rgba.rgb + rgba.rgb * u_global_ambient;
"#;

/// The `#define` that selects a mode's parts of the shaders.
fn define(mode: Mode) -> &'static str {
    match mode {
        Mode::Lit => "#define LIT\n",
        Mode::LitTextured => "#define LIT\n#define TEXTURED\n",
        Mode::Sky => "#define SKY\n",
        Mode::Unlit => "#define UNLIT\n",
    }
}

/// A shader's source with the mode's `#define`s after its `#version` line.
fn with_defines(source: &str, mode: Mode) -> String {
    match source.split_once('\n') {
        Some((version, rest)) => format!("{version}\n{}{rest}", define(mode)),
        None => source.to_owned(),
    }
}

/// The vertex shader for `mode` and `lights`: one unrolled term per light.
fn vertex_source(mode: Mode, lights: &[LightKind]) -> String {
    let mut source = with_defines(VERTEX_HEAD, mode);
    if !matches!(mode, Mode::Lit | Mode::LitTextured) {
        source.push_str("#endif\n");
        return source;
    }
    for (i, kind) in lights.iter().enumerate() {
        source.push_str(&match kind {
            LightKind::Directional => {
                format!("    c += directional({i}, n, to_eye, rgba.rgb, props);\n")
            }
            LightKind::Spot => {
                format!("    c += spot({i}, world.xyz, n, to_eye, rgba.rgb, props);\n")
            }
            LightKind::Off => String::new(),
        });
    }
    source.push_str("    v_colour = vec4(clamp(c, 0.0, 1.0), rgba.a);\n}\n#endif\n");
    source
}

const FRAGMENT: &str = r#"#version 330
in vec4 v_colour;
in float v_fog;
#ifdef TEXTURED
in vec2 v_uv;
#endif
#ifdef SKY
in vec3 v_sky;
#endif
#ifdef LIT
flat in int v_object;
#endif

uniform sampler2D u_texture;
uniform samplerCube u_sky;
uniform int u_fog;
uniform vec2 u_fog_range;
uniform vec3 u_fog_colour;

layout(location = 0) out vec4 o_colour;
layout(location = 1) out int o_object;

void main() {
    vec4 c = v_colour;
#ifdef TEXTURED
    c *= texture(u_texture, v_uv);
#endif
#ifdef SKY
    c *= texture(u_sky, v_sky);
#endif
    if (u_fog != 0) {
        float f = clamp((u_fog_range.y - v_fog) / (u_fog_range.y - u_fog_range.x), 0.0, 1.0);
        c.rgb = mix(u_fog_colour, c.rgb, f);
    }
    o_colour = c;
#ifdef LIT
    o_object = v_object;
#else
    o_object = -1;
#endif
}
"#;

/// The linked program and its uniforms' locations.
pub(super) struct Program {
    pub(super) program: glow::Program,
    pub(super) view_proj: Option<glow::UniformLocation>,
    pub(super) model: Option<glow::UniformLocation>,
    pub(super) normal_mat: Option<glow::UniformLocation>,
    pub(super) slot: Option<glow::UniformLocation>,
    pub(super) rgba: Option<glow::UniformLocation>,
    pub(super) props: Option<glow::UniformLocation>,
    pub(super) eye: Option<glow::UniformLocation>,
    pub(super) forward: Option<glow::UniformLocation>,
    pub(super) tex_s: Option<glow::UniformLocation>,
    pub(super) tex_t: Option<glow::UniformLocation>,
    pub(super) light_pos: Option<glow::UniformLocation>,
    pub(super) light_dir: Option<glow::UniformLocation>,
    pub(super) light_ambient: Option<glow::UniformLocation>,
    pub(super) light_diffuse: Option<glow::UniformLocation>,
    pub(super) light_specular: Option<glow::UniformLocation>,
    pub(super) light_att: Option<glow::UniformLocation>,
    pub(super) light_spot: Option<glow::UniformLocation>,
    pub(super) global_ambient: Option<glow::UniformLocation>,
    pub(super) fog: Option<glow::UniformLocation>,
    pub(super) fog_range: Option<glow::UniformLocation>,
    pub(super) fog_colour: Option<glow::UniformLocation>,
}

fn context_error(detail: String) -> RenderError {
    RenderError::Context { detail }
}

impl Program {
    /// Compiles and links the program for `lights`, and binds its samplers to texture units 0 (materials),
    /// 1 (2D texture) and 2 (sky).
    ///
    /// # Safety
    /// `gl`'s context must be current on this thread.
    pub(super) unsafe fn new(
        gl: &glow::Context,
        mode: Mode,
        lights: &[LightKind],
    ) -> Result<Self, RenderError> {
        let vertex = vertex_source(mode, lights);
        let fragment = with_defines(FRAGMENT, mode);
        unsafe {
            let program = gl.create_program().map_err(context_error)?;
            let mut shaders = Vec::new();
            for (kind, source) in [
                (glow::VERTEX_SHADER, vertex.as_str()),
                (glow::FRAGMENT_SHADER, fragment.as_str()),
            ] {
                let shader = gl.create_shader(kind).map_err(context_error)?;
                gl.shader_source(shader, source);
                gl.compile_shader(shader);
                if !gl.get_shader_compile_status(shader) {
                    let log = gl.get_shader_info_log(shader);
                    return Err(context_error(format!(
                        "compiling the renderer's shader: {log}"
                    )));
                }
                gl.attach_shader(program, shader);
                shaders.push(shader);
            }
            gl.link_program(program);
            if !gl.get_program_link_status(program) {
                let log = gl.get_program_info_log(program);
                return Err(context_error(format!(
                    "linking the renderer's shaders: {log}"
                )));
            }
            for shader in shaders {
                gl.detach_shader(program, shader);
                gl.delete_shader(shader);
            }
            gl.use_program(Some(program));
            let at = |name: &str| gl.get_uniform_location(program, name);
            gl.uniform_1_i32(at("u_materials").as_ref(), 0);
            gl.uniform_1_i32(at("u_texture").as_ref(), 1);
            gl.uniform_1_i32(at("u_sky").as_ref(), 2);
            Ok(Self {
                view_proj: at("u_view_proj"),
                model: at("u_model"),
                normal_mat: at("u_normal_mat"),
                slot: at("u_slot"),
                rgba: at("u_rgba"),
                props: at("u_props"),
                eye: at("u_eye"),
                forward: at("u_forward"),
                tex_s: at("u_tex_s"),
                tex_t: at("u_tex_t"),
                light_pos: at("u_light_pos"),
                light_dir: at("u_light_dir"),
                light_ambient: at("u_light_ambient"),
                light_diffuse: at("u_light_diffuse"),
                light_specular: at("u_light_specular"),
                light_att: at("u_light_att"),
                light_spot: at("u_light_spot"),
                global_ambient: at("u_global_ambient"),
                fog: at("u_fog"),
                fog_range: at("u_fog_range"),
                fog_colour: at("u_fog_colour"),
                program,
            })
        }
    }
}
