//! Recordings of Saffron runs and their 3D replay in the browser.
//!
//! A [`Recording`] holds what a replay draws at the display rate (60 frames per second by
//! default): the robot's bodies with their URDF visual shapes (meshes as convex hulls; a body
//! without visuals shows its collision shapes or fitted capsules), each body's pose per frame
//! (quantized to 1 mm — coarser only beyond ±32 m — and 1/32767 per quaternion component,
//! packed as base64), the CoM, the
//! ground's contact forces, the ground and its break, the landing, and the signals of a small
//! synchronized plot; whole-body recordings also keep the configuration `q` per frame.
//! [`record_whole_body`] runs a whole-body scenario and records it; [`record_saff`] records a
//! SAFF run (two boxes on a rail). [`replay_html`] writes one self-contained HTML page with
//! three.js (MIT, `vendor/three/`) and the recording inlined.

mod base64;
mod html;
mod recording;
mod saff;
mod whole_body;

pub use html::replay_html;
pub use recording::{
    pose, Body, BodyShape, Configuration, FrameRate, Geometry, GroundInfo, Recording,
    RecordingError, Series, DEFAULT_FPS, FORMAT, POSITION_UNIT, QUATERNION_UNIT, VERSION,
};
pub use saff::{record_saff, FOOT_BOX, TRUNK_BOX};
pub use whole_body::{record_whole_body, record_whole_body_observed};
