//! The 8-connected regions of a binary image and the outer border of each.
//!
//! The mask is given as a predicate `inside(x, y)`. Regions are found by union–find
//! over the runs of each row (two runs of adjacent rows are connected when they
//! overlap or touch diagonally); each region's outer border is then traced from its
//! topmost, leftmost pixel by the border following of Suzuki and Abe (1985) for an
//! outer border — the pixels OpenCV's `findContours(RETR_EXTERNAL,
//! CHAIN_APPROX_NONE)` lists, from the same first pixel. (imageproc's
//! `find_contours` implements the same algorithm but needs the `image` crate, a copy
//! of the mask and a newer Rust than this crate's; the outer borders are all we need.)
//!
//! The area of a region is measured as OpenCV users do on the border: the shoelace
//! area of the polygon through the border pixel centres plus half its perimeter plus
//! one (for a region without holes, about its pixel count).

use super::{ImageView, Sample};

/// One outer border.
#[derive(Debug, Clone, PartialEq)]
pub struct Border {
    /// The border pixels `[x, y]` in order (a pixel may repeat where the region is one
    /// pixel wide), starting at the region's topmost, leftmost pixel.
    pub pixels: Vec<[i32; 2]>,
    /// `|shoelace area| + perimeter/2 + 1` of the border polygon (pixels²).
    pub area: f64,
    /// Number of pixels in the region.
    pub count: usize,
}

#[derive(Debug, Clone, Copy)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32, // exclusive
}

/// Scratch space for [`RegionFinder::outer_borders`] (reused between frames).
#[derive(Debug, Default, Clone)]
pub struct RegionFinder {
    runs: Vec<Run>,
    parent: Vec<u32>,
    row_start: Vec<usize>,
    first_run: Vec<u32>,
    counts: Vec<usize>,
}

/// Neighbour offsets, counter-clockwise on the screen (x right, y down): E, NE, N,
/// NW, W, SW, S, SE.
const DIRS: [(i32, i32); 8] = [
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        // the smaller index (earlier in raster order) is the root
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi as usize] = lo;
    }
}

impl RegionFinder {
    /// An empty finder.
    pub fn new() -> Self {
        Self::default()
    }

    /// The outer borders of the 8-connected regions of `inside` on a `width × height`
    /// grid, in raster order of their first pixel.
    pub fn outer_borders(
        &mut self,
        width: usize,
        height: usize,
        inside: impl Fn(usize, usize) -> bool,
    ) -> Vec<Border> {
        self.runs.clear();
        self.row_start.clear();
        for y in 0..height {
            self.row_start.push(self.runs.len());
            let mut x = 0;
            while x < width {
                if inside(x, y) {
                    let x0 = x;
                    while x < width && inside(x, y) {
                        x += 1;
                    }
                    self.runs.push(Run {
                        y: y as u32,
                        x0: x0 as u32,
                        x1: x as u32,
                    });
                } else {
                    x += 1;
                }
            }
        }
        self.link_and_trace(width, height, inside)
    }

    /// [`Self::outer_borders`] of the pixels of `image` whose value satisfies
    /// `inside`; the rows are scanned 64 or 16 samples at a time where they do not
    /// change.
    #[inline(always)]
    pub fn outer_borders_of<T: Sample>(
        &mut self,
        image: ImageView<'_, T>,
        inside: impl Fn(f32) -> bool + Copy,
    ) -> Vec<Border> {
        const CHUNK: usize = 16;
        const WIDE: usize = 64;
        let (width, height) = (image.width(), image.height());
        self.runs.clear();
        self.row_start.clear();
        for y in 0..height {
            self.row_start.push(self.runs.len());
            let row = image.row(y);
            let mut x = 0;
            let mut state = false; // inside a run
            let mut x0 = 0;
            // samples before `fine` are scanned by CHUNKs (a WIDE chunk there changes)
            let mut fine = 0;
            while x < width {
                // a WIDE chunk of one value in the current state: one test
                if x >= fine && x + WIDE <= width {
                    let chunk = &row[x..x + WIDE];
                    if T::same_value(chunk) && inside(chunk[0].to_f32()) == state {
                        x += WIDE;
                        continue;
                    }
                    fine = x + WIDE;
                }
                // whole chunks in the current state (no early exit: vectorizable)
                if x + CHUNK <= width {
                    let chunk = &row[x..x + CHUNK];
                    // a run of one value (most of a rendered image): one test
                    if T::same_value(chunk) && inside(chunk[0].to_f32()) == state {
                        x += CHUNK;
                        continue;
                    }
                    let same = if state {
                        chunk.iter().fold(true, |acc, v| acc & inside(v.to_f32()))
                    } else {
                        !chunk.iter().fold(false, |acc, v| acc | inside(v.to_f32()))
                    };
                    if same {
                        x += CHUNK;
                        continue;
                    }
                }
                let end = (x + CHUNK).min(width);
                while x < end {
                    let v = inside(row[x].to_f32());
                    if v != state {
                        if v {
                            x0 = x;
                        } else {
                            self.runs.push(Run {
                                y: y as u32,
                                x0: x0 as u32,
                                x1: x as u32,
                            });
                        }
                        state = v;
                    }
                    x += 1;
                }
            }
            if state {
                self.runs.push(Run {
                    y: y as u32,
                    x0: x0 as u32,
                    x1: width as u32,
                });
            }
        }
        self.link_and_trace(width, height, |x, y| inside(image.at(x, y)))
    }

    /// Links the runs of `self.runs` (8-connectivity) and traces the outer border of
    /// each region.
    fn link_and_trace(
        &mut self,
        width: usize,
        height: usize,
        inside: impl Fn(usize, usize) -> bool,
    ) -> Vec<Border> {
        self.row_start.push(self.runs.len());
        let n = self.runs.len();
        self.parent.clear();
        self.parent.extend(0..n as u32);
        for y in 1..height {
            let (mut i, end_prev) = (self.row_start[y - 1], self.row_start[y]);
            for j in self.row_start[y]..self.row_start[y + 1] {
                let run = self.runs[j];
                // previous-row runs that end before this one starts (diagonal: x1 < x0)
                while i < end_prev && self.runs[i].x1 < run.x0 {
                    i += 1;
                }
                let mut k = i;
                while k < end_prev && self.runs[k].x0 <= run.x1 {
                    union(&mut self.parent, j as u32, k as u32);
                    k += 1;
                }
            }
        }
        // Regions: root run index -> first run (the root, by construction) and count.
        self.first_run.clear();
        self.counts.clear();
        self.counts.resize(n, 0);
        for j in 0..n {
            let r = find(&mut self.parent, j as u32) as usize;
            if r == j {
                self.first_run.push(j as u32);
            }
            self.counts[r] += (self.runs[j].x1 - self.runs[j].x0) as usize;
        }
        let inside_at = |x: i32, y: i32| {
            x >= 0
                && y >= 0
                && (x as usize) < width
                && (y as usize) < height
                && inside(x as usize, y as usize)
        };
        let mut borders = Vec::with_capacity(self.first_run.len());
        for &r in &self.first_run {
            let run = self.runs[r as usize];
            let count = self.counts[r as usize];
            let pixels = trace_outer(run.x0 as i32, run.y as i32, count, &inside_at);
            let area = border_area(&pixels);
            borders.push(Border {
                pixels,
                area,
                count,
            });
        }
        borders
    }
}

/// Suzuki–Abe outer border following from `(x, y)`, the topmost, leftmost pixel of
/// its region (its west neighbour is outside). At most `8·count + 8` steps.
fn trace_outer(x: i32, y: i32, count: usize, inside: &impl Fn(i32, i32) -> bool) -> Vec<[i32; 2]> {
    let start = [x, y];
    let step = |p: [i32; 2], d: usize| [p[0] + DIRS[d].0, p[1] + DIRS[d].1];
    // 3.1: clockwise from the west neighbour, the first pixel inside.
    let mut first = None;
    for k in 1..8 {
        let d = (4 + 8 - k) % 8;
        let q = step(start, d);
        if inside(q[0], q[1]) {
            first = Some(q);
            break;
        }
    }
    let Some(first) = first else {
        return vec![start];
    };
    let mut pixels = vec![start];
    let (mut prev, mut cur) = (first, start);
    let limit = 8 * count + 8;
    for _ in 0..limit {
        // 3.3: counter-clockwise from the direction of `prev`, the next pixel inside.
        let d_prev = DIRS
            .iter()
            .position(|&(dx, dy)| cur[0] + dx == prev[0] && cur[1] + dy == prev[1])
            .unwrap_or(0);
        let mut next = prev;
        for k in 1..=8 {
            let q = step(cur, (d_prev + k) % 8);
            if inside(q[0], q[1]) {
                next = q;
                break;
            }
        }
        // 3.5: back at the start, coming from the first pixel's side: done.
        if next == start && cur == first {
            break;
        }
        prev = cur;
        cur = next;
        pixels.push(cur);
    }
    if pixels.len() > 1 && pixels.last() == Some(&start) {
        pixels.pop();
    }
    pixels
}

/// `|shoelace| + perimeter/2 + 1` of the closed polygon through the pixel centres.
fn border_area(pixels: &[[i32; 2]]) -> f64 {
    let n = pixels.len();
    let (mut twice, mut perimeter) = (0.0f64, 0.0f64);
    for i in 0..n {
        let a = pixels[i];
        let b = pixels[if i + 1 == n { 0 } else { i + 1 }];
        twice += f64::from(a[0]) * f64::from(b[1]) - f64::from(b[0]) * f64::from(a[1]);
        perimeter += f64::from(b[0] - a[0]).hypot(f64::from(b[1] - a[1]));
    }
    0.5 * twice.abs() + 0.5 * perimeter + 1.0
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a failed expectation fails the test
mod tests {
    use super::*;

    fn borders_of(mask: &[&str]) -> Vec<Border> {
        let h = mask.len();
        let w = mask[0].len();
        let grid: Vec<Vec<bool>> = mask
            .iter()
            .map(|r| r.chars().map(|c| c == '#').collect())
            .collect();
        RegionFinder::new().outer_borders(w, h, |x, y| grid[y][x])
    }

    #[test]
    fn a_square_is_one_region_with_its_border_in_order() {
        let b = borders_of(&["......", ".###..", ".###..", ".###..", "......"]);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].count, 9);
        assert_eq!(b[0].pixels[0], [1, 1]);
        assert_eq!(b[0].pixels.len(), 8);
        // consecutive border pixels are 8-neighbours, and every border pixel is inside
        let p = &b[0].pixels;
        for i in 0..p.len() {
            let (a, c) = (p[i], p[(i + 1) % p.len()]);
            assert!((a[0] - c[0]).abs() <= 1 && (a[1] - c[1]).abs() <= 1 && a != c);
        }
        // shoelace 4 + perimeter 8 / 2 + 1 = 9 = the pixel count
        assert!((b[0].area - 9.0).abs() < 1e-12);
    }

    #[test]
    fn diagonal_touch_connects_and_holes_stay_inside() {
        let b = borders_of(&[
            ".......", ".#.....", "..#....", "...###.", "...#.#.", "...###.", ".......",
        ]);
        assert_eq!(b.len(), 1, "{b:?}");
        assert_eq!(b[0].count, 10);
        assert_eq!(b[0].pixels[0], [1, 1]);
        // every pixel of the region that touches the outside is on the border
        for q in [
            [1, 1],
            [2, 2],
            [3, 3],
            [4, 3],
            [5, 3],
            [3, 4],
            [5, 4],
            [3, 5],
            [4, 5],
            [5, 5],
        ] {
            assert!(b[0].pixels.contains(&q), "{q:?} missing");
        }
    }

    #[test]
    fn separate_regions_in_raster_order() {
        let b = borders_of(&["#...##", "#.....", "...#..", "......"]);
        assert_eq!(b.len(), 3);
        assert_eq!(b[0].pixels[0], [0, 0]);
        assert_eq!(b[1].pixels[0], [4, 0]);
        assert_eq!(b[2].pixels, vec![[3, 2]]);
        assert_eq!((b[0].count, b[1].count, b[2].count), (2, 2, 1));
    }

    #[test]
    fn u_shapes_join_below() {
        let b = borders_of(&["#.#", "#.#", "###"]);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].count, 7);
        // down the left side, along the bottom, up the right arm and back down it
        // and along the inside of the notch (Suzuki–Abe's outer border of a U)
        let expected = [
            [0, 0],
            [0, 1],
            [0, 2],
            [1, 2],
            [2, 2],
            [2, 1],
            [2, 0],
            [2, 1],
            [1, 2],
            [0, 1],
        ];
        assert_eq!(b[0].pixels, expected.to_vec());
    }

    #[test]
    fn a_disk_matches_its_pixel_count() {
        let (w, h) = (60usize, 50usize);
        let b = RegionFinder::new().outer_borders(w, h, |x, y| {
            let (dx, dy) = (x as f64 - 30.2, y as f64 - 24.7);
            dx * dx + dy * dy < 18.0 * 18.0
        });
        assert_eq!(b.len(), 1);
        let rel = (b[0].area - b[0].count as f64).abs() / b[0].count as f64;
        assert!(rel < 0.02, "area {} count {}", b[0].area, b[0].count);
    }

    #[test]
    fn chunked_row_scan_matches_the_pixel_predicate() {
        // random blobs of every width, runs ending on and across chunk boundaries
        let (w, h) = (53usize, 37usize);
        let mut rng = crate::test_rng::Lcg::new(12345);
        let mut next = || rng.high() as u32;
        for trial in 0..20 {
            let density = 2 + trial % 5;
            let data: Vec<u8> = (0..w * h)
                .map(|_| {
                    if next() % density as u32 == 0 {
                        20
                    } else {
                        220
                    }
                })
                .collect();
            let view = ImageView::contiguous(&data, w, h).unwrap();
            let mut f = RegionFinder::new();
            let by_pixel = f.outer_borders(w, h, |x, y| data[y * w + x] < 100);
            let by_rows = f.outer_borders_of(view, |v| v < 100.0);
            assert_eq!(by_pixel, by_rows, "trial {trial}");
            // floats (the smoothed image), values varying inside a class
            let floats: Vec<f32> = data
                .iter()
                .enumerate()
                .map(|(i, &v)| f32::from(v) + 0.25 * (i % 3) as f32)
                .collect();
            let view = ImageView::contiguous(&floats, w, h).unwrap();
            assert_eq!(
                by_pixel,
                f.outer_borders_of(view, |v| v < 100.0),
                "trial {trial}"
            );
        }
    }
}
