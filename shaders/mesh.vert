#version 330
// Instanced lit meshes (bone cylinders, joint spheres).  Per instance: a model matrix (the
// unit mesh scaled and placed in world metres, before the character's offset) and a colour
// (rgb, a = highlight 0..1).
uniform mat4 u_view_proj;
uniform float u_shadow;        // 1: flatten onto the ground (contact shadow)
in vec3 in_pos;
in vec3 in_normal;
in mat4 in_model;
in vec4 in_color;
out vec3 v_normal;
out vec3 v_world;
out vec4 v_color;
void main() {
    vec4 w = in_model * vec4(in_pos, 1.0);
    vec3 s = vec3(dot(in_model[0].xyz, in_model[0].xyz), dot(in_model[1].xyz, in_model[1].xyz),
                  dot(in_model[2].xyz, in_model[2].xyz));
    v_normal = normalize(mat3(in_model) * (in_normal / max(s, vec3(1e-12))));
    if (u_shadow > 0.5) {
        // oblique projection from a light high above, slightly tilted
        vec3 L = normalize(vec3(0.25, 1.0, 0.15));
        w.xyz = w.xyz - L * (w.y / L.y);
        w.y = 0.002;
    }
    v_world = w.xyz;
    v_color = in_color;
    gl_Position = u_view_proj * w;
}
