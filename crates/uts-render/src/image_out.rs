//! PNG output of the shaded image (8-bit RGB), the normal image (8-bit
//! RGB) and the depth image (16-bit grey, big-endian samples as PNG needs).

use std::io::Write;

use thiserror::Error;

use crate::shade::{DepthImage, RgbImage};

/// A PNG could not be written.
#[derive(Debug, Error)]
#[error("cannot write PNG: {0}")]
pub struct PngError(#[from] png::EncodingError);

/// Writes an RGB image as PNG.
pub fn write_rgb_png<W: Write>(out: W, img: &RgbImage) -> Result<(), PngError> {
    let mut enc = png::Encoder::new(out, img.width, img.height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header()?;
    w.write_image_data(&img.rgb)?;
    w.finish()?;
    Ok(())
}

/// Writes a depth image as a 16-bit greyscale PNG.
pub fn write_depth_png<W: Write>(out: W, img: &DepthImage) -> Result<(), PngError> {
    let mut enc = png::Encoder::new(out, img.width, img.height);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    let mut w = enc.write_header()?;
    let bytes: Vec<u8> = img.values.iter().flat_map(|v| v.to_be_bytes()).collect();
    w.write_image_data(&bytes)?;
    w.finish()?;
    Ok(())
}
