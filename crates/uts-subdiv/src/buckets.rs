//! A uniform 2D bucket grid over boxes, for the chart domain's point
//! location and distance queries: every item is listed in each cell its
//! (expanded) box overlaps, cells in compressed rows, items in the order
//! given (so queries are deterministic).

use glam::DVec2;

/// Items bucketed by cell.
#[derive(Clone, Debug, Default)]
pub struct Buckets {
    o: DVec2,
    inv: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Buckets {
    /// Buckets for the boxes `(min, max)` (item `i` is box `i`) over the
    /// region `lo..hi`, in cells of side about `cell` (at most `max_cells`
    /// cells).
    pub fn new(
        lo: DVec2,
        hi: DVec2,
        cell: f64,
        max_cells: usize,
        boxes: &[(DVec2, DVec2)],
    ) -> Buckets {
        let size = (hi - lo).max(DVec2::splat(1e-12));
        let mut cs = cell.max(1e-12);
        let cells = |cs: f64| ((size.x / cs).ceil().max(1.0), (size.y / cs).ceil().max(1.0));
        while {
            let (x, y) = cells(cs);
            x * y > max_cells.max(1) as f64
        } {
            cs *= 1.5;
        }
        let (fx, fy) = cells(cs);
        let (nx, ny) = (fx as usize, fy as usize);
        let inv = 1.0 / cs;
        let mut b = Buckets {
            o: lo,
            inv,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
        };
        let range = |b: &Buckets, lo: DVec2, hi: DVec2| {
            let (x0, y0) = b.ij(lo);
            let (x1, y1) = b.ij(hi);
            (x0, y0, x1, y1)
        };
        for bx in boxes {
            let (x0, y0, x1, y1) = range(&b, bx.0, bx.1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    b.start[y * nx + x + 1] += 1;
                }
            }
        }
        for c in 0..nx * ny {
            b.start[c + 1] += b.start[c];
        }
        let mut fill = b.start.clone();
        b.items = vec![0; b.start[nx * ny] as usize];
        for (i, bx) in boxes.iter().enumerate() {
            let (x0, y0, x1, y1) = range(&b, bx.0, bx.1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let c = y * nx + x;
                    b.items[fill[c] as usize] = i as u32;
                    fill[c] += 1;
                }
            }
        }
        b
    }

    fn ij(&self, p: DVec2) -> (usize, usize) {
        let d = (p - self.o) * self.inv;
        let c = |v: f64, n: usize| {
            if v.is_nan() || v < 0.0 {
                0
            } else {
                (v as usize).min(n - 1)
            }
        };
        (c(d.x, self.nx), c(d.y, self.ny))
    }

    /// The items whose boxes overlap the cell of `p` (clamped to the
    /// grid).
    pub fn at(&self, p: DVec2) -> &[u32] {
        if self.nx == 0 {
            return &[];
        }
        let (x, y) = self.ij(p);
        let c = y * self.nx + x;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// Every box containing a point is listed in that point's cell.
        #[test]
        fn boxes_containing_a_point_are_found(
            pts in proptest::collection::vec((0.0f64..10.0, 0.0f64..10.0, 0.0f64..3.0), 1..40),
            q in (0.0f64..12.0, 0.0f64..12.0),
            cell in 0.3f64..4.0,
        ) {
            let boxes: Vec<(DVec2, DVec2)> = pts.iter().map(|&(x, y, r)| (DVec2::new(x, y), DVec2::new(x + r, y + r))).collect();
            let b = Buckets::new(DVec2::ZERO, DVec2::splat(13.0), cell, 64, &boxes);
            let p = DVec2::new(q.0, q.1);
            let found = b.at(p);
            for (i, bx) in boxes.iter().enumerate() {
                if p.x >= bx.0.x && p.x <= bx.1.x && p.y >= bx.0.y && p.y <= bx.1.y {
                    proptest::prop_assert!(found.contains(&(i as u32)));
                }
            }
        }
    }
}
