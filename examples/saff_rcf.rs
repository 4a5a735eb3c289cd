//! RCF on the SAFF model through the library API: build the model, the controller and the
//! exact simulator, stand, lose the ground at t = 1 s, fall 1.8 m, land, stand again.
//!
//! `cargo run --release --example saff_rcf`

use saffron::control::saff::{RelativeReference, SaffController, SaffControllerKind, SaffGains};
use saffron::multibody::{load_urdf, Data, Root};
use saffron::sim::{ExactSaffSim, Ground, SaffParams, SaffState};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/saff.urdf");
    let model = load_urdf(urdf, Root::Fixed)?;
    let mut data = Data::new(&model);
    let params = SaffParams::default(); // 40 kg trunk, 10 kg foot, as in models/saff.urdf
    let (m1, m2) = (params.m_trunk, params.m_foot);
    // Critically damped relative task: d_R = 2 √(k_R m_R), m_R = m2 m / m1 (eq. 29).
    let k = 5000.0;
    let d = 2.0 * (k * m2 * (m1 + m2) / m1).sqrt();
    let gains = SaffGains {
        stiffness: k,
        damping: d,
        foot_stiffness: k,
        foot_damping: d,
    };
    let mut controller = SaffController::new(&model, SaffControllerKind::Rcf, gains)?;
    controller.set_reference(
        RelativeReference {
            z: 1.0,
            zdot: 0.0,
            zddot: 0.0,
        },
        0.0,
    );

    // Standing at rest with the CoM 0.9 m above the foot.
    let initial = SaffState::standing((m1 + m2) * 0.9 / m1);
    let mut sim = ExactSaffSim::new(params, Ground::breaking(1.0, 1.8), 1e-3, initial)?;
    let mut policy = |_t: f64, s: &SaffState| {
        controller
            .torque(&model, &mut data, &s.q(), &s.v())
            .unwrap_or(f64::NAN)
    };
    for _ in 0..3000 {
        let record = sim.step(&mut policy)?;
        if let Some(t) = record.landed_at {
            println!("landed at t = {t:.4} s");
        }
    }
    let s = sim.state();
    let z_r = s.z_com(&params) - s.z_foot;
    println!(
        "t = {:.3} s: z_R = {z_r:.9} m, tracking error {:+.3e} m",
        s.t,
        z_r - 1.0
    );
    Ok(())
}
