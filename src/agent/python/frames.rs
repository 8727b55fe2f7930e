//! CARLA's frames for a leaderboard agent: rco's world is right-handed (x east, y north, yaw
//! counter-clockwise in radians); CARLA's is left-handed (x east, y south, yaw clockwise in
//! degrees), its GNSS is latitude/longitude on a sphere around a map origin and its compass
//! is the heading clockwise from north. rco's world origin is latitude 0, longitude 0.

/// The Earth radius CARLA's GNSS sensor uses (m).
pub const EARTH_RADIUS_M: f64 = 6_378_137.0;

/// A point of rco's world (x east, y north) in CARLA's coordinates (x east, y south).
pub fn carla_xy(x_m: f64, y_m: f64) -> [f64; 2] {
    [x_m, -y_m]
}

/// A heading of rco's (counter-clockwise from east, rad) as CARLA's yaw (clockwise, degrees).
pub fn carla_yaw_deg(yaw_rad: f64) -> f64 {
    -yaw_rad.to_degrees()
}

/// Latitude and longitude (degrees) of a point of rco's world, origin at (0°, 0°): north is
/// +y, east is +x (equirectangular, as CARLA's GNSS near its origin).
pub fn lat_lon(x_m: f64, y_m: f64) -> [f64; 2] {
    let lat = (y_m / EARTH_RADIUS_M).to_degrees();
    let lon = (x_m / EARTH_RADIUS_M).to_degrees();
    [lat, lon]
}

/// CARLA's compass (rad in 0..2π, clockwise from north) for rco's heading.
pub fn compass_rad(yaw_rad: f64) -> f64 {
    (std::f64::consts::FRAC_PI_2 - yaw_rad).rem_euclid(std::f64::consts::TAU)
}

/// CARLA's IMU reading for the car: accelerometer x, y, z (m/s², x forward, y right, z up,
/// gravity's reaction on z), gyroscope x, y, z (rad/s; z clockwise), compass (rad).
pub fn imu(ego: &crate::vehicle::EgoState) -> [f64; 7] {
    [
        ego.accel_x_mps2,
        -ego.accel_y_mps2,
        9.81,
        0.0,
        0.0,
        -ego.yaw_rate_rps,
        compass_rad(ego.yaw_rad),
    ]
}

/// CARLA's GNSS reading for the car: latitude, longitude (degrees), altitude (m).
pub fn gnss(ego: &crate::vehicle::EgoState) -> [f64; 3] {
    let [lat, lon] = lat_lon(ego.x_m, ego.y_m);
    [lat, lon, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn headings_map_to_carla_yaw_and_compass() {
        // East: CARLA yaw 0, compass 90°; north: yaw −90 (CARLA's y points south), compass 0.
        assert!(carla_yaw_deg(0.0).abs() < 1e-12);
        assert!((compass_rad(0.0) - FRAC_PI_2).abs() < 1e-12);
        assert!((carla_yaw_deg(FRAC_PI_2) + 90.0).abs() < 1e-9);
        assert!(compass_rad(FRAC_PI_2).abs() < 1e-12);
        // West: compass 270°; south: 180°.
        assert!((compass_rad(PI) - 1.5 * PI).abs() < 1e-12);
        assert!((compass_rad(-FRAC_PI_2) - PI).abs() < 1e-12);
    }

    #[test]
    fn gnss_grows_north_and_east_at_the_meridian_scale() {
        let [lat, lon] = lat_lon(1000.0, 2000.0);
        // One degree is about 111.3 km on CARLA's sphere.
        assert!((lat * 111_319.49 - 2000.0).abs() < 0.5, "{lat}");
        assert!((lon * 111_319.49 - 1000.0).abs() < 0.5, "{lon}");
        assert_eq!(carla_xy(3.0, 4.0), [3.0, -4.0]);
    }
}
