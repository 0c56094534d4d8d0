//! The segmented human cloud in 3D, one colour per body part (the style of the thesis'
//! Fig. 3.5, right): `segmented.png` of `tact pg perceive`.

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;
use tact_framework::spatial::Transform;
use tact_posture_generation::parts::{Part, PartClouds};

/// DejaVu Sans (Bitstream Vera licence, see assets/fonts/DejaVuSans-LICENSE.txt).
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// One colour per part, in [`Part::ALL`] order: left limbs warm, right limbs cool, the
/// midline in greys and greens, so that a left/right swap shows at a glance.
const COLOURS: [[u8; 3]; Part::COUNT] = [
    [0xe3, 0x77, 0xc2], // Head
    [0xbc, 0xbd, 0x22], // Neck
    [0x2c, 0xa0, 0x2c], // Torso
    [0x8c, 0x56, 0x4b], // Pelvis
    [0x1f, 0x77, 0xb4], // RUpperArm
    [0x17, 0xbe, 0xcf], // RForearm
    [0x94, 0x67, 0xbd], // RHand
    [0xd6, 0x27, 0x28], // LUpperArm
    [0xff, 0x7f, 0x0e], // LForearm
    [0xff, 0xbb, 0x78], // LHand
    [0x39, 0x3b, 0x79], // RThigh
    [0x6b, 0x6e, 0xcf], // RLowerLeg
    [0x9c, 0x9e, 0xde], // RFoot
    [0x84, 0x3c, 0x39], // LThigh
    [0xad, 0x49, 0x4a], // LLowerLeg
    [0xe7, 0x96, 0x9c], // LFoot
];

/// The colour of a part index (`None` for any other label code).
pub fn part_colour(code: u8) -> Option<[u8; 3]> {
    COLOURS.get(code as usize).copied()
}

/// Draws the sub-clouds (world frame) seen from beside the camera, with a legend.
pub fn draw(path: &Path, clouds: &PartClouds, camera: &Transform) -> Result<()> {
    // Registering again in one process replaces the same bytes; the result is only an error
    // when the font cannot be parsed.
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow!("the bundled font could not be loaded"))?;
    let all: Vec<_> = clouds.iter().flat_map(|(_, c)| c.iter()).collect();
    if all.is_empty() {
        return Err(anyhow!("no segmented point to draw in {}", path.display()));
    }
    let range = |f: &dyn Fn(&nalgebra::Vector3<f64>) -> f64| {
        let (lo, hi) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(f(p)), b.max(f(p)))
            });
        let pad = 0.05 * (hi - lo).max(0.1);
        (lo - pad)..(hi + pad)
    };
    let (xr, yr, zr) = (range(&|p| p.x), range(&|p| p.y), range(&|p| p.z));
    let root = BitMapBackend::new(path, (1200, 1000)).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {e}", path.display());
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("segmented human point cloud (16 parts)", ("sans-serif", 28))
        .margin(20)
        .build_cartesian_3d(xr, zr, yr)
        .map_err(err)?;
    // Look along the camera's horizontal viewing direction (plotters' yaw is about its
    // vertical axis, the world's z here).
    let view = camera.rotation.column(2);
    let yaw = view.y.atan2(view.x);
    chart.with_projection(|mut p| {
        // 0.5 rad off the camera's line of sight shows the clouds' depth, as Fig. 3.5 does.
        p.yaw = std::f64::consts::FRAC_PI_2 - yaw + 0.5;
        p.pitch = 0.35;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style(("sans-serif", 14))
        .max_light_lines(3)
        .draw()
        .map_err(err)?;
    for (part, cloud) in clouds.iter() {
        let [r, g, b] = COLOURS[part.index()];
        let colour = RGBColor(r, g, b);
        chart
            .draw_series(
                cloud
                    .iter()
                    .map(|p| Circle::new((p.x, p.z, p.y), 1, colour.filled())),
            )
            .map_err(err)?
            .label(format!("{} ({})", part.name(), cloud.len()))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
