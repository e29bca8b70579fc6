// The assignment's algorithm in its own contract (GLSL 1.10), written by the project:
// its rays turned into an orthonormal frame about the normal, cosine weighted, a sample
// on the background open, the background white; the frame turned by Turn (and
// mirrored by Mirror) about the normal. gl/user/floor.py runs it at several turns to
// measure how far a correct shader may differ from another by its choice of frame.

uniform sampler2DRect DiffuseBuffer;
uniform sampler2DRect PositionBuffer;

#define MAX_RAYS 100
uniform int NumRays;
uniform vec3 SampleRays[MAX_RAYS];
uniform float SampleRadius;
uniform mat4 ProjectionMatrix;
uniform vec2 ScreenSize;
uniform float Turn;  // radians: the tangent frame turned about the normal
uniform float Mirror;  // 1: the bitangent mirrored

vec3 decode(vec2 e) {
    vec3 n;
    n.z = 2.0 * dot(e, e) - 1.0;
    n.xy = normalize(e) * sqrt(max(1.0 - n.z * n.z, 0.0));
    return n;
}

void main() {
    vec4 p = texture2DRect(PositionBuffer, gl_FragCoord.xy);
    if (p.z == 0.0) {
        gl_FragColor = vec4(1.0);
        return;
    }
    vec3 n = decode(vec2(texture2DRect(DiffuseBuffer, gl_FragCoord.xy).a, p.a));
    vec3 helper = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 t = normalize(helper - n * dot(helper, n));
    vec3 b0 = cross(n, t);
    t = cos(Turn) * t + sin(Turn) * b0;
    vec3 b = cross(n, t) * (Mirror > 0.5 ? -1.0 : 1.0);
    float open = 0.0;
    float total = 0.0;
    for (int i = 0; i < MAX_RAYS; i++) {
        if (i >= NumRays) break;
        vec3 r = SampleRays[i];
        vec3 d = t * r.x + b * r.y + n * r.z;
        float w = max(dot(d, n), 0.0);
        vec3 sample = p.xyz + SampleRadius * d;
        vec4 clip = ProjectionMatrix * vec4(sample, 1.0);
        vec2 texel = (clip.xy / clip.w * 0.5 + 0.5) * ScreenSize;
        float stored = texture2DRect(PositionBuffer, texel).z;
        bool blocked = stored != 0.0 && stored > sample.z;
        total += w;
        if (!blocked) open += w;
    }
    float v = total > 0.0 ? open / total : 1.0;
    gl_FragColor = vec4(v, v, v, 1.0);
}
