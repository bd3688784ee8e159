//! Hand-made inputs through the whole mesh pipeline, each checked by `Mesh::validate`.

use mortonmesh::{Feature, Layout, Mesh, Polygon};

fn feat(material: u32, polygons: Vec<Polygon>) -> Feature {
    Feature {
        name: format!("m{material}"),
        material,
        polygons,
    }
}

fn mesh(d: u32, features: Vec<Feature>) -> (Layout, Mesh) {
    let l = Layout::new(d, features).unwrap();
    let m = Mesh::from_layout(&l).unwrap();
    m.validate(&l).unwrap_or_else(|e| panic!("{e}"));
    (l, m)
}

fn area_with(m: &Mesh, region: u32) -> i64 {
    m.triangles
        .chunks_exact(3)
        .zip(&m.regions)
        .filter(|(_, &r)| r == region)
        .map(|(t, _)| {
            let p = |i: usize| {
                let v = m.vertices[t[i] as usize];
                (v[0] as i64, v[1] as i64)
            };
            let (a, b, c) = (p(0), p(1), p(2));
            (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
        })
        .sum::<i64>()
}

#[test]
fn empty_input_is_two_triangles() {
    for d in [0, 1, 5, 29] {
        let (_, m) = mesh(d, vec![]);
        assert_eq!(m.triangle_count(), 2);
        assert_eq!(m.vertices.len(), 4);
        assert!(m.regions.iter().all(|&r| r == 0));
        assert_eq!(m.boundary_tags.len(), 4);
    }
}

#[test]
fn unit_domain_with_unit_square_and_triangle() {
    let (_, m) = mesh(0, vec![feat(2, vec![Polygon::rect(0, 0, 1, 1)])]);
    assert_eq!(m.triangle_count(), 2);
    assert!(m.regions.iter().all(|&r| r == 2));
    let tri = Polygon::new(vec![[0, 0], [1, 0], [0, 1]], vec![]);
    let (_, m) = mesh(0, vec![feat(4, vec![tri])]);
    assert_eq!(m.triangle_count(), 2);
    assert_eq!(area_with(&m, 4), 1);
}

#[test]
fn polygon_equal_to_q() {
    let (_, m) = mesh(4, vec![feat(1, vec![Polygon::rect(0, 0, 16, 16)])]);
    assert!(m.regions.iter().all(|&r| r == 1));
    assert_eq!(area_with(&m, 1), 2 * 256);
}

#[test]
fn unit_square_and_right_triangle_inside() {
    let tri = Polygon::new(vec![[5, 5], [6, 5], [5, 6]], vec![]);
    let (_, m) = mesh(
        3,
        vec![feat(1, vec![Polygon::rect(1, 1, 2, 2)]), feat(2, vec![tri])],
    );
    assert_eq!(area_with(&m, 1), 2);
    assert_eq!(area_with(&m, 2), 1);
    assert_eq!(area_with(&m, 0), 2 * 64 - 3);
}

#[test]
fn hole_with_island() {
    let ring = Polygon::new(
        vec![[2, 2], [30, 2], [30, 30], [2, 30]],
        vec![vec![[8, 8], [8, 24], [24, 24], [24, 8]]],
    );
    let island = Polygon::new(
        vec![[12, 12], [20, 12], [20, 16], [16, 20], [12, 20]],
        vec![],
    );
    let (_, m) = mesh(5, vec![feat(1, vec![ring]), feat(3, vec![island])]);
    assert_eq!(area_with(&m, 1), 2 * (28 * 28 - 16 * 16));
    assert_eq!(area_with(&m, 3), 2 * (64 - 8));
}

#[test]
fn long_diagonals_across_q_and_border_edges() {
    let diamond = Polygon::new(vec![[32, 0], [64, 32], [32, 64], [0, 32]], vec![]);
    let (_, m) = mesh(6, vec![feat(5, vec![diamond])]);
    assert_eq!(area_with(&m, 5), 2 * 2048);
    let strip = Polygon::new(vec![[0, 0], [64, 0], [64, 3], [0, 3]], vec![]);
    let band = Polygon::new(vec![[0, 4], [64, 4], [60, 8], [4, 8]], vec![]);
    let (_, m) = mesh(6, vec![feat(1, vec![strip]), feat(2, vec![band])]);
    assert_eq!(area_with(&m, 1), 2 * 192);
    assert_eq!(area_with(&m, 2), 2 * (4 * 60));
}

#[test]
fn features_one_unit_apart() {
    let a = Polygon::rect(3, 3, 10, 6);
    let b = Polygon::rect(3, 7, 10, 9);
    let c = Polygon::new(vec![[11, 3], [14, 6], [11, 6]], vec![]);
    let (_, m) = mesh(4, vec![feat(1, vec![a, b]), feat(2, vec![c])]);
    assert_eq!(area_with(&m, 1), 2 * (21 + 14));
    assert_eq!(area_with(&m, 2), 9);
}

#[test]
fn validate_rejects_broken_meshes() {
    let ring = Polygon::new(
        vec![[2, 2], [12, 2], [12, 12], [2, 12]],
        vec![vec![[5, 5], [5, 9], [9, 9], [9, 5]]],
    );
    let (l, m) = mesh(4, vec![feat(1, vec![ring])]);
    let broken = |f: &dyn Fn(&mut Mesh)| {
        let mut b = m.clone();
        f(&mut b);
        b.validate(&l).is_err()
    };
    assert!(broken(&|b| b.triangles.swap(0, 1)), "clockwise");
    assert!(
        broken(&|b| {
            let i = b.regions.iter().position(|&r| r == 1).unwrap();
            b.regions[i] = 0;
        }),
        "region"
    );
    assert!(
        broken(&|b| b.regions.iter_mut().for_each(|r| *r = 1 - *r)),
        "all regions flipped"
    );
    assert!(
        broken(&|b| {
            b.boundary_tags.pop();
            b.boundary_edges.truncate(b.boundary_edges.len() - 2);
        }),
        "boundary"
    );
    assert!(
        broken(&|b| {
            let t = b.boundary_tags.len() - 1;
            b.boundary_tags[t] = 7;
        }),
        "tag"
    );
    assert!(
        broken(&|b| {
            b.vertices.push(b.vertices[0]);
        }),
        "duplicate vertex"
    );
    assert!(
        broken(&|b| {
            b.triangles.truncate(b.triangles.len() - 3);
            b.regions.pop();
        }),
        "area"
    );
    assert!(broken(&|b| b.vertices[0][0] += 1), "moved vertex");
    // A mesh of the empty layout does not respect the ring.
    let empty = Mesh::from_layout(&Layout::empty(4).unwrap()).unwrap();
    assert!(empty.validate(&l).is_err());
}
