//! The regime of fixtures/logs/seed-e0.1-clump.mcap (fixtures/regenerate.sh): the seed scene at
//! e = 0.1, A = 12.8 mm, dt = tau_H/30, six periods after it settled. The grains sit still in the
//! lab while the box slides round them and grazes them at its turning points: eta ~ 0.07 against
//! the quasi-particle 0.86, a clump, yet its centre of mass swings over 0.7 of the gap, locked to
//! the drive, with the wall impulse at fixed phases, which the classifier once called
//! collect-and-collide (confidence 0.88).

use std::path::PathBuf;

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/logs/seed-e0.1-clump.mcap")
}

#[test]
fn the_seed_at_e_0_1_is_clumped_not_collect_and_collide() {
    let path = fixture();
    let bytes = std::fs::metadata(&path).unwrap().len();
    assert!(bytes <= 2_000_000, "{bytes} bytes");
    let (rec, a) = gdamp_analyze::analyse_log(&path).unwrap();
    assert!(a.complete);
    assert_eq!(rec.params.scene.material.restitution, 0.1);
    let f = &a.regime_features;
    assert_eq!(a.regime, "clumped", "{:?}", a.classification);
    assert!(a.regime_confidence > 0.8, "{:?}", a.classification);

    // what makes it a clump: little work for a large swing, the centre of mass in anti-phase
    let eta = a.eta_mean.unwrap();
    assert!(eta < 0.15, "eta {eta}");
    let qp = a.quasi_particle.eta_model.unwrap();
    assert!(eta < 0.2 * qp, "eta {eta} against the quasi-particle {qp}");
    let phase = f.com_phase_deg.unwrap().abs();
    assert!(phase > 170.0, "{f:?}");
    // the lab-frame motion of the centre of mass: the box's A plus the relative fundamental
    let c = a.com_fit.as_ref().unwrap().harmonics[0];
    let amp = rec.params.scene.drive.amplitude;
    let (re, im) = (
        amp + c.amplitude * c.phase_deg.to_radians().cos(),
        c.amplitude * c.phase_deg.to_radians().sin(),
    );
    assert!(
        re.hypot(im) < 0.2 * amp,
        "lab-frame amplitude {} m",
        re.hypot(im)
    );
    // the walls' work is the quadrature part of that motion: eta = (pi/4)(C/A)|sin phase|
    let eta_com = std::f64::consts::FRAC_PI_4 * -im / amp;
    assert!((eta_com - eta).abs() < 0.1 * eta, "{eta_com} against {eta}");

    // and what fooled the classifier before: swing, phase lock and impulse lock all met
    for name in ["com_swing", "phase_lock", "impulse_phase_lock"] {
        let k = a
            .classification
            .criteria
            .iter()
            .find(|k| k.regime == "collect-and-collide" && k.feature == name)
            .unwrap();
        assert!(k.met > 0.8, "{k:?}");
    }
    assert!(a.classification.scores.collect_and_collide < 0.05);
    // no lump, so the gap is the packing estimate, not a layer measured from the frames
    assert_eq!(
        a.quasi_particle.gap_source,
        gdamp_analyze::GapSource::PackingEstimate
    );
}
