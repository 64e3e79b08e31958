//! PNG output round-trips through the image crate.

use mlmap_labeling::image_out::{
    elevation_image, label_image, label_overlay_image, save_png, traversability_image, UNKNOWN_GREY,
};
use mlmap_labeling::{GridGeometry, GridLayer};

#[test]
fn grid_and_label_pngs_are_written_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let g = GridGeometry::new([0.0, 0.0], 0.1, [3, 2]).unwrap();
    let layer = GridLayer::from_values(g, vec![0.0, 0.5, 1.0, f32::NAN, 0.25, 0.75]).unwrap();

    let elevation_path = dir.path().join("elevation.png");
    save_png(&elevation_image(&layer, None), &elevation_path).unwrap();
    let back = image::open(&elevation_path).unwrap().to_rgb8();
    assert_eq!(back.dimensions(), (3, 2));
    // Bottom-left pixel is cell (0, 0), the lowest height → blue; top-left is unknown.
    assert_eq!(back.get_pixel(0, 1).0, [0, 0, 255]);
    assert_eq!(*back.get_pixel(0, 0), UNKNOWN_GREY);
    assert_eq!(back.get_pixel(2, 1).0, [255, 0, 0]);

    let trav_path = dir.path().join("traversability.png");
    save_png(&traversability_image(&layer), &trav_path).unwrap();
    let back = image::open(&trav_path).unwrap().to_rgb8();
    assert_eq!(back.get_pixel(2, 1).0, [0, 255, 0]);

    let labels = [1u8, 0, 255, 1];
    let label_path = dir.path().join("000000.png");
    save_png(&label_image(2, 2, &labels).unwrap(), &label_path).unwrap();
    let back = image::open(&label_path).unwrap().to_luma8();
    assert_eq!(back.into_raw(), labels.to_vec());
    let overlay = label_overlay_image(2, 2, &labels).unwrap();
    assert_eq!(overlay.get_pixel(1, 0).0, [255, 0, 0]);
    assert!(label_image(3, 3, &labels).is_err());
}

#[test]
fn writing_to_a_missing_folder_is_an_error() {
    let g = GridGeometry::new([0.0, 0.0], 0.1, [2, 2]).unwrap();
    let layer = GridLayer::filled(g, 0.5);
    let err = save_png(&traversability_image(&layer), "no/such/folder/t.png").unwrap_err();
    assert!(err.to_string().contains("t.png"));
}
