#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

layout(location = VERTEX_POSITION_LOCATION) in vec3 in_position;
layout(location = VERTEX_NORMAL_LOCATION) in vec3 in_normal;
layout(location = VERTEX_UV_LOCATION) in vec2 in_uv;
#if TANGENT_SIGNED
// A glTF tangent: xyz along +u (unit), w the bitangent's sign (src/scene/mesh/format.rs).
layout(location = VERTEX_TANGENT_U_LOCATION) in vec4 in_tangent;
#else
layout(location = VERTEX_TANGENT_U_LOCATION) in vec3 in_tangent_u;
layout(location = VERTEX_TANGENT_V_LOCATION) in vec3 in_tangent_v;
#endif
layout(location = VERTEX_COLOR_LOCATION) in vec4 in_color;
layout(location = VERTEX_MATERIAL_UV_LOCATION) in vec3 in_material_uv;
layout(location = VERTEX_UV_ORIGIN_LOCATION) in vec4 in_uv_origin;

#include "varyings.glsl"

void main() {
    vec4 world = frame.model * vec4(in_position, 1.0);
    mat3 linear = mat3(frame.model);
    out_world = world.xyz;
    // Normals transform with the inverse transpose; the cofactor matrix is that up
    // to a positive scale, which the fragment shader normalises away.
    mat3 cofactor = mat3(cross(linear[1], linear[2]), cross(linear[2], linear[0]), cross(linear[0], linear[1]));
    out_normal = cofactor * in_normal;
    out_uv = in_uv;
#if TANGENT_SIGNED
    // The frame's directions; the fragment stage gives them the triangle's lengths.
    out_tangent_u = linear * in_tangent.xyz;
    out_tangent_v = linear * (in_tangent.w * cross(in_normal, in_tangent.xyz));
#else
    out_tangent_u = linear * in_tangent_u;
    out_tangent_v = linear * in_tangent_v;
#endif
    out_color = in_color;
    out_material_uv = in_material_uv;
    out_uv_origin = in_uv_origin;
    // `precise`: the same position in every pass that draws with this shader (the
    // depth pre-pass and the hatching pass test against each other's depth).
    precise vec4 position = frame.view_proj * world;
    gl_Position = position;
}
