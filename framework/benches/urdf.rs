//! URDF loading times: chains of 1 000 to 20 000 links (parse, checks and model build;
//! the text is made once outside the timing), and the bundled Pepper file.
//!
//! The old loader was cubic in the depth of the tree (4 000 links took 27 s); the chain
//! sizes show the growth is now linear.

use std::path::Path;
use tact_framework::{Model, RootJoint};

fn main() {
    divan::main();
}

/// `n` links in a chain of revolute joints, each link with an inertia.
fn chain(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\">\n");
    for i in 0..n {
        s += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" \
             ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n"
        );
        if i > 0 {
            s += &format!(
                "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child \
                 link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/><limit \
                 lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
                i - 1
            );
        }
    }
    s + "</robot>\n"
}

#[divan::bench(args = [1_000, 5_000, 20_000], sample_count = 20)]
fn load_chain(bencher: divan::Bencher, n: usize) {
    let xml = chain(n);
    bencher
        .bench(|| Model::from_urdf_str(divan::black_box(&xml), RootJoint::Fixed, "chain").unwrap());
}

#[divan::bench]
fn load_pepper(bencher: divan::Bencher) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../plugins/robots/pepper/urdf/pepper.urdf");
    let xml = std::fs::read_to_string(path).unwrap();
    bencher.bench(|| {
        Model::from_urdf_str(divan::black_box(&xml), RootJoint::Planar, "pepper").unwrap()
    });
}
