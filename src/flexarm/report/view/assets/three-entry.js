// Entry of the three.js bundle inlined into flexarm's 3D views (flexarm.report.view).
// `make vendor-three` bundles it with esbuild into three.bundle.min.js (one classic script
// that defines window.THREE with only these names, so no module loader or network is needed).
export {
  AmbientLight, ArrowHelper, BufferAttribute, BufferGeometry, CanvasTexture, Color,
  CylinderGeometry, DirectionalLight, GridHelper, Group, HemisphereLight, Line,
  LineBasicMaterial, LineDashedMaterial, Mesh, MeshBasicMaterial, MeshStandardMaterial,
  OrthographicCamera, PerspectiveCamera, Quaternion, REVISION, Scene, SphereGeometry, Sprite,
  SpriteMaterial, Vector3, WebGLRenderer,
} from "three";
export { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
