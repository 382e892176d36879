// The shaders of the 3D view (view3d.js): every piece reads its nodes' current positions from
// the state texture (one RGB32F texel per node, uploaded once per frame): the whole triangles
// by their vertex index, the corner tiles and the cracks by the node attributes they carry.

export const STATE_GLSL = /* glsl */ `
  uniform highp sampler2D uState;   // per node: current x, y, z
  uniform int uTexWidth;
  uniform float uProject;           // 1: project onto the initial sphere
  uniform float uRadius;
  vec3 nodePosition(int i) {
    return texelFetch(uState, ivec2(i % uTexWidth, i / uTexWidth), 0).xyz;
  }
  vec3 nodePosition(float node) {
    return nodePosition(int(node + 0.5));
  }
  vec3 shown(vec3 p) {
    return uProject > 0.5 ? normalize(p) * uRadius : p;
  }
  // A point rigidly attached to an anchor: on the sphere, the anchor is projected first so
  // that the offset keeps its size however far the anchor has flown.
  vec3 shownOffset(vec3 anchor, vec3 offset) {
    return uProject > 0.5 ? normalize(normalize(anchor) * uRadius + offset) * uRadius : anchor + offset;
  }
`;

const SHADE_GLSL = /* glsl */ `
  // Flat shading from the screen-space derivatives of the view-space position.
  vec3 shade(vec3 base, vec3 viewPos) {
    vec3 n = normalize(cross(dFdx(viewPos), dFdy(viewPos)));
    vec3 l = normalize(vec3(0.35, 0.55, 1.0));
    return base * (0.5 + 0.5 * abs(dot(n, l)));
  }
`;

// The triangles whose corners are all in one fragment: indexed, one vertex per node (the index
// is the node, gl_VertexID), colours as a vertex attribute updated in place.
export const MAIN_VERT = /* glsl */ `
  ${STATE_GLSL}
  in vec3 fcolor;
  out vec3 vColor;
  out vec3 vViewPos;
  void main() {
    vec3 p = shown(nodePosition(gl_VertexID));
    vColor = fcolor;
    vec4 mv = modelViewMatrix * vec4(p, 1.0);
    vViewPos = mv.xyz;
    gl_Position = projectionMatrix * mv;
  }
`;

export const MAIN_FRAG = /* glsl */ `
  precision highp float;
  ${SHADE_GLSL}
  in vec3 vColor;
  in vec3 vViewPos;
  out vec4 outColor;
  void main() { outColor = vec4(shade(vColor, vViewPos), 1.0); }
`;

// The triangles that span two or more fragments, each cut into its three Voronoi corner tiles
// (node, edge midpoint, circumcentre, edge midpoint): a tile moves rigidly with its node and has
// its node's fragment colour, so nothing is stretched across a gap and, on the sphere, colour
// boundaries run along the dual Voronoi edges, where the cracks are drawn.
export const SPLIT_VERT = /* glsl */ `
  ${STATE_GLSL}
  in float node;                    // the tile's node
  in vec3 fcolor;
  out vec3 vColor;
  out vec3 vViewPos;
  void main() {
    // position: the vertex's offset from its node in the initial configuration
    vec3 p = shownOffset(nodePosition(node), position);
    vColor = fcolor;
    vec4 mv = modelViewMatrix * vec4(p, 1.0);
    vViewPos = mv.xyz;
    gl_Position = projectionMatrix * mv;
  }
`;

export const CRACK_VERT = /* glsl */ `
  ${STATE_GLSL}
  in vec2 bondNodes;                // the bond's two nodes
  void main() {
    // The crack moves with the midpoint of its bond; position = offset from the initial midpoint.
    vec3 pi = nodePosition(bondNodes.x);
    vec3 pj = nodePosition(bondNodes.y);
    vec3 p = shownOffset(0.5 * (pi + pj), position);
    if (uProject > 0.5) p *= 1.0015;
    gl_Position = projectionMatrix * modelViewMatrix * vec4(p, 1.0);
  }
`;

export const CRACK_FRAG = /* glsl */ `
  precision highp float;
  uniform vec3 uColor;
  out vec4 outColor;
  void main() { outColor = vec4(uColor, 1.0); }
`;
