/* A hand-written C twin of the native world (antjax/engine/kernels/world.py's ``act`` in
 * driver.episodes' GIVEN loop: behaviour bits and robot orders given per step), built and run
 * by scripts/benchmark_c_twin.py to measure how far the numba kernel is from C on a machine.
 * It is a measuring stick, not an engine: the script checks its final worlds against the
 * native engine's, bit for bit, and reports the speed of both.
 *
 * Every constant (cell packing, relay rule, column and counter indices) comes from the Python
 * modules that own them as -D flags, and the world buffer's offsets come from ``layout`` in
 * meta.bin, so nothing here is a copied number.
 *
 *   world_twin DIR REPEATS   (DIR holds the script's *.bin; writes DIR/final.bin; JSON out)
 */
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { M_WORLDS, M_LENGTH, M_STEPS, M_ROBOTS, M_GEO_COLS, M_ROWS, M_SET_MASK, M_OCC, M_RX,
       M_CNT, M_FIELDS };

static void *slurp(const char *dir, const char *name) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); exit(2); }
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    void *p = malloc(len > 0 ? len : 1);
    if (fread(p, 1, len, f) != (size_t)len) { perror(path); exit(2); }
    fclose(f);
    return p;
}

static inline int imax(int a, int b) { return a > b ? a : b; }
static inline int imin(int a, int b) { return a < b ? a : b; }

/* One timestep: robots ``order`` act one after another (world.py's ``act``, line for line). */
static void act(int32_t *ws, const int32_t *wc, const int32_t *geo, int gcols, const int32_t *dist,
                const uint32_t *bits, const int32_t *order, const int32_t *rows, int n_rows,
                int set_mask, const int32_t *meta) {
    int w = wc[W_WIDTH], h = wc[W_HEIGHT], n = wc[W_ROBOTS], cap = wc[W_CAPACITY];
    int handoffs_on = wc[W_HANDOFFS] != 0, relays_on = wc[W_RELAYS] != 0, ring = wc[W_RING];
    unsigned occ = meta[M_OCC], rx = meta[M_RX], cnt = meta[M_CNT];
    unsigned ry = rx + n, rh = rx + 2 * n, rc = rx + 3 * n, rm = rx + 4 * n, rf = rx + 5 * n,
             rr = rx + 6 * n;
    int handoffs = 0, delivered = 0, removed = 0, attempted = 0, blocked = 0, relayed = 0;
    for (int j = 0; j < n; j++) {
        int i = order[j];
        uint32_t b = bits[i];
        int x = ws[rx + i], y = ws[ry + i], hd = ws[rh + i], load = ws[rc + i];
        int load_from = ws[rf + i], relay_load = ws[rr + i];
        for (int q = 0; q < n_rows; q++) {
            const int32_t *r = rows + 5 * q;
            int beh = r[0];
            if (((b >> beh) & 1u) == 0) continue;
            int lateral = r[1], forward = r[2], turn = r[3], pickup = r[4];
            const int32_t *g = geo + gcols * hd;
            if (beh == DUMP && load > 0) {
                int outside = 0;
                for (int c = 0; c < 2; c++) {
                    int amount = (load + 1 - c) / 2;
                    if (amount <= 0) continue;
                    unsigned k = (unsigned)((y + g[G_FRONT + 2 * c + 1]) * w + x + g[G_FRONT + 2 * c]);
                    int d = dist[k];
                    int offer = (d >= ring) & (load_from - d >= RELAY_MIN);
                    ws[k] = (((ws[k] >> UNIT_SHIFT) + amount) << UNIT_SHIFT) | (OFFERED * offer) |
                            (i + 1);
                    int out = amount * (d > 0);
                    delivered += amount - out;
                    outside += out;
                }
                relayed += imax(relay_load - outside, 0);
                load = 0, load_from = NO_LOAD, relay_load = 0;
            }
            int moved = 0, translates = lateral != 0 || forward != 0;
            if (translates) { /* branch-free, as in world.py */
                int nx = x + lateral * g[G_RIGHT] + forward * g[G_FORWARD];
                int ny = y + lateral * g[G_RIGHT + 1] + forward * g[G_FORWARD + 1];
                int inside = (nx >= 0) & (ny >= 0) & (nx <= w - 2) & (ny <= h - 2);
                unsigned top = occ + inside * (ny * w + nx);
                unsigned block[4] = {top, top + 1, top + w, top + w + 1};
                moved = inside;
                for (int c = 0; c < 4; c++) moved &= (ws[block[c]] == 0) | (ws[block[c]] == i + 1);
                unsigned old = occ + y * w + x;
                int keep = 1 - moved, mark = moved * (i + 1);
                ws[old] *= keep, ws[old + 1] *= keep, ws[old + w] *= keep, ws[old + w + 1] *= keep;
                for (int c = 0; c < 4; c++) ws[block[c]] = ws[block[c]] * keep + mark;
                x += moved * (nx - x), y += moved * (ny - y);
                attempted += 1, blocked += keep;
            }
            int turns = moved | !translates | (beh == DUMP);
            hd = (hd + turn * turns) & 3;
            if (moved && pickup != 0) {
                const int32_t *g2 = geo + gcols * hd;
                for (int c = 0; c < 2; c++) {
                    int room = cap - load;
                    if (room <= 0) break;
                    unsigned k = (unsigned)((y + g2[G_FRONT + 2 * c + 1]) * w + x + g2[G_FRONT + 2 * c]);
                    int units = ws[k] >> UNIT_SHIFT;
                    if (units == 0) continue;
                    int d = dist[k], last = (ws[k] & MAX_ROBOTS) - 1;
                    int handed = (d > 0) & (last >= 0) & (last != i);
                    int offered = (ws[k] & OFFERED) != 0;
                    if (handed & !(handoffs_on & (relays_on | !offered))) continue;
                    int take = imin(units, room);
                    ws[k] -= take << UNIT_SHIFT;
                    load_from = imin(load_from + FAR * (load == 0), d);
                    load += take;
                    removed += take * (d == 0);
                    handoffs += take * handed;
                    relay_load += take * (handed & offered);
                }
            }
        }
        ws[rx + i] = x, ws[ry + i] = y, ws[rh + i] = hd, ws[rc + i] = load;
        ws[rf + i] = load_from, ws[rr + i] = relay_load;
        int on = 0, off = 0;
        for (int bit = 0; bit < N_MEMORY_BITS; bit++) {
            on |= ((b >> (4 + 2 * bit)) & 1) << bit;
            off |= ((b >> (5 + 2 * bit)) & 1) << bit;
        }
        int wins = on & (~off | set_mask);
        ws[rm + i] = (ws[rm + i] | wins) & ~(off & ~wins);
    }
    ws[cnt + HANDOFFS] += handoffs, ws[cnt + DELIVERED] += delivered, ws[cnt + REMOVED] += removed;
    ws[cnt + ATTEMPTED] += attempted, ws[cnt + BLOCKED] += blocked, ws[cnt + RELAYED] += relayed;
}

int main(int argc, char **argv) {
    if (argc != 3) { fprintf(stderr, "usage: world_twin DIR REPEATS\n"); return 2; }
    const char *dir = argv[1];
    int repeats = atoi(argv[2]);
    int32_t *meta = slurp(dir, "meta.bin"), *wc = slurp(dir, "wc.bin"), *geo = slurp(dir, "geo.bin");
    int32_t *rows = slurp(dir, "rows.bin"), *start = slurp(dir, "start.bin");
    int32_t *orders = slurp(dir, "orders.bin");
    uint32_t *given = slurp(dir, "given.bin");
    int s_n = meta[M_WORLDS], len = meta[M_LENGTH], t_n = meta[M_STEPS], n = meta[M_ROBOTS];
    int w = wc[W_WIDTH], h = wc[W_HEIGHT];
    int32_t *dist = malloc(sizeof(int32_t) * w * h); /* world.py's dump_distances */
    for (int cy = 0; cy < h; cy++)
        for (int cx = 0; cx < w; cx++)
            dist[cy * w + cx] = imax(imax(wc[W_X0] - cx, cx - (wc[W_X1] - 1)),
                                     imax(imax(wc[W_Y0] - cy, cy - (wc[W_Y1] - 1)), 0));
    int32_t *final = malloc(sizeof(int32_t) * (size_t)s_n * len);
    double best = 1e300, total = 0;
    for (int rep = 0; rep < repeats; rep++) {
        double t0 = omp_get_wtime();
#pragma omp parallel for schedule(dynamic, 16)
        for (int s = 0; s < s_n; s++) {
            int32_t *ws = final + (size_t)s * len;
            memcpy(ws, start + (size_t)s * len, sizeof(int32_t) * len);
            for (int t = 0; t < t_n; t++) {
                size_t at = ((size_t)s * t_n + t) * n;
                act(ws, wc, geo, meta[M_GEO_COLS], dist, given + at, orders + at, rows,
                    meta[M_ROWS], meta[M_SET_MASK], meta);
            }
        }
        double dt = omp_get_wtime() - t0;
        best = dt < best ? dt : best;
        total += dt;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/final.bin", dir);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(final, sizeof(int32_t), (size_t)s_n * len, f) != (size_t)s_n * len) {
        perror(path);
        return 2;
    }
    fclose(f);
    printf("{\"threads\": %d, \"run_s_best\": %.6f, \"run_s_mean\": %.6f}\n",
           omp_get_max_threads(), best, total / repeats);
    return 0;
}
