//! Protects the sedan's measured dynamics: each figure of `rco dynamics` must stay in a real
//! mid-size sedan's range (the foundation issue's acceptance ranges).

use rco::dynamics::characterise;

#[test]
fn dynamics_land_in_a_real_sedans_ranges() {
    let r = characterise().expect("characterisation runs");
    assert!(
        (7.0..=12.0).contains(&r.zero_to_100_kmh_s),
        "0-100 km/h {} s",
        r.zero_to_100_kmh_s
    );
    assert!(
        (35.0..=45.0).contains(&r.braking_100_to_0_dry_m),
        "dry braking {} m",
        r.braking_100_to_0_dry_m
    );
    assert!(
        r.braking_100_to_0_wet_m >= 1.3 * r.braking_100_to_0_dry_m,
        "wet {} m vs dry {} m",
        r.braking_100_to_0_wet_m,
        r.braking_100_to_0_dry_m
    );
    assert!(
        (5.0..=6.5).contains(&r.min_turning_radius_m),
        "turning radius {} m",
        r.min_turning_radius_m
    );
    assert!(
        (160.0..=260.0).contains(&r.top_speed_kmh),
        "top speed {} km/h",
        r.top_speed_kmh
    );
    assert!((r.mass_kg - 1500.0).abs() < 1.0 && (r.wheelbase_m - 2.7).abs() < 0.01);
}

#[test]
fn braking_distance_follows_friction() {
    // v²/(2μg) with drag and rolling resistance helping a little: within 5 % of the ideal.
    for mu in [0.9, 0.6, 0.3] {
        let d = rco::dynamics::braking_distance(mu).expect("brakes");
        let ideal = (100.0f64 / 3.6).powi(2) / (2.0 * mu * 9.81);
        assert!(
            d < ideal && d > 0.95 * ideal,
            "mu {mu}: {d} m vs ideal {ideal} m"
        );
    }
}
