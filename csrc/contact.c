/*
 * contact.c -- force laws of touching pairs of equal spheres.
 *
 * Normal: Hertz + Kuwabara-Kono with the no-attraction clamp (physics.md section 2).
 * Tangential: continuous spring-dashpot-sliders for sliding, rolling and torsion, or Luding's
 * classic reset (physics.md section 3).  Geometry for the force on i from j (section 0):
 * r_ij = r_i - r_j, n = r_ij / |r_ij|, overlap xi = d - |r_ij|, dxi/dt = -v_ij.n.
 * The laws run over all candidate pairs at once, vectorised (hyb_contacts_eval); the
 * reactions are the same for C-SDS and classic SDS, which differ only in how the springs
 * evolve.  hyb_slider (one C-SDS slider, the reference of the tests) and hyb_slider_reset
 * (Luding's reset, applied after each classic step in contacts.c) are single sliders.
 */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

void hyb_slider(double k, double gamma, double f_c, int dim, const double *xi, const double *v,
                double *reaction, double *dxi) {
    /* Trial reaction F_tr = k xi + gamma v; stick if |F_tr| <= F_c (section 3). */
    double ftr[3], m2 = 0.0;
    for (int a = 0; a < dim; a++) {
        ftr[a] = k * xi[a] + gamma * v[a];
        m2 += ftr[a] * ftr[a];
    }
    double m = sqrt(m2);
    if (m <= f_c) {
        for (int a = 0; a < dim; a++) {
            reaction[a] = -ftr[a];
            dxi[a] = v[a];
        }
    } else {
        /* slip: the spring relaxes towards the Coulomb limit, never gaining energy */
        double s = f_c / m;
        for (int a = 0; a < dim; a++) {
            double fce = s * ftr[a];
            reaction[a] = -fce;
            dxi[a] = (fce - k * xi[a]) / gamma;
        }
    }
}

void hyb_slider_reset(double k, double gamma, double f_c, int dim, double *xi, const double *v) {
    double ftr[3], m2 = 0.0;
    for (int a = 0; a < dim; a++) {
        ftr[a] = k * xi[a] + gamma * v[a];
        m2 += ftr[a] * ftr[a];
    }
    double m = sqrt(m2);
    if (m > f_c) {
        double s = f_c / m;
        for (int a = 0; a < dim; a++) xi[a] = (s * ftr[a] - gamma * v[a]) / k;
    }
}

/* One C-SDS slider on scalars, branch-free (stick and slip both computed, then selected), so
 * that hyb_contacts_eval's loop vectorises.  Same operations in the same order as
 * hyb_slider: the selected values are bitwise the same. */
static inline void slider3_select(double k, double gamma, double f_c, double x0, double x1,
                                  double x2, double v0, double v1, double v2, double *r0,
                                  double *r1, double *r2, double *d0, double *d1, double *d2) {
    double t0 = k * x0 + gamma * v0, t1 = k * x1 + gamma * v1, t2 = k * x2 + gamma * v2;
    double m = sqrt(t0 * t0 + t1 * t1 + t2 * t2);
    int stick = m <= f_c;
    double s = f_c / m;
    double e0 = s * t0, e1 = s * t1, e2 = s * t2;
    *r0 = stick ? -t0 : -e0;
    *r1 = stick ? -t1 : -e1;
    *r2 = stick ? -t2 : -e2;
    *d0 = stick ? v0 : (e0 - k * x0) / gamma;
    *d1 = stick ? v1 : (e1 - k * x1) / gamma;
    *d2 = stick ? v2 : (e2 - k * x2) / gamma;
}

static inline void slider1_select(double k, double gamma, double f_c, double x0, double v0,
                                  double *r0, double *d0) {
    double t0 = k * x0 + gamma * v0;
    double m = sqrt(t0 * t0);
    int stick = m <= f_c;
    double e0 = f_c / m * t0;
    *r0 = stick ? -t0 : -e0;
    *d0 = stick ? v0 : (e0 - k * x0) / gamma;
}

/* Blocks of a chunk of hyb_contacts_eval (N_BLOCKS blocks of `stride` doubles). */
enum { R0, R1, R2, V0, V1, V2, WI0, WI1, WI2, WJ0, WJ1, WJ2, S0, E0 = S0 + HYB_SPRING_LEN,
       VM0 = E0 + HYB_SPRING_LEN, FN = VM0 + HYB_SPRING_LEN, OUT0, N_BLOCKS = OUT0 + 10 };

/* The laws of sections 2-3 on contiguous arrays of pairs: no gathers, no branches.  Writes
 * the C-SDS spring rates (E), the relative velocities v_t, v_r, w_s and clamped F_n of
 * classic SDS's reset (VM, FN), the reactions and the overlap (OUT). */
__attribute__((target_clones("avx512f", "avx2", "default")))
static void contacts_kernel(const hyb_params *p, int nc, double *restrict b, int stride) {
    const double k_n = p->k_n, g_n = p->gamma_n, k_t = p->k_t, g_t = p->gamma_t,
                 k_r = p->k_r, g_r = p->gamma_r, k_s = p->k_s, g_s = p->gamma_s;
    const double mu_t = p->mu_t, mu_r = p->mu_r, mu_s = p->mu_s, l_s = p->torsion_length,
                 R_r = p->rolling_radius;
#define B(k) (b + (size_t)(k) * (size_t)stride)
    const double *restrict rx = B(R0), *restrict ry = B(R1), *restrict rz = B(R2);
    const double *restrict ux = B(V0), *restrict uy = B(V1), *restrict uz = B(V2);
    const double *restrict ix = B(WI0), *restrict iy = B(WI1), *restrict iz = B(WI2);
    const double *restrict jx = B(WJ0), *restrict jy = B(WJ1), *restrict jz = B(WJ2);
    const double *restrict q0 = B(S0), *restrict q1 = B(S0 + 1), *restrict q2 = B(S0 + 2),
                           *restrict q3 = B(S0 + 3), *restrict q4 = B(S0 + 4),
                           *restrict q5 = B(S0 + 5), *restrict q6 = B(S0 + 6);
    double *restrict e0 = B(E0), *restrict e1 = B(E0 + 1), *restrict e2 = B(E0 + 2),
                     *restrict e3 = B(E0 + 3), *restrict e4 = B(E0 + 4), *restrict e5 = B(E0 + 5),
                     *restrict e6 = B(E0 + 6);
    double *restrict m0 = B(VM0), *restrict m1 = B(VM0 + 1), *restrict m2 = B(VM0 + 2),
                     *restrict m3 = B(VM0 + 3), *restrict m4 = B(VM0 + 4),
                     *restrict m5 = B(VM0 + 5), *restrict m6 = B(VM0 + 6);
    double *restrict fn = B(FN);
    double *restrict Fx = B(OUT0), *restrict Fy = B(OUT0 + 1), *restrict Fz = B(OUT0 + 2);
    double *restrict Tix = B(OUT0 + 3), *restrict Tiy = B(OUT0 + 4), *restrict Tiz = B(OUT0 + 5);
    double *restrict Tjx = B(OUT0 + 6), *restrict Tjy = B(OUT0 + 7), *restrict Tjz = B(OUT0 + 8);
    double *restrict XI = B(OUT0 + 9);
#undef B
#pragma omp simd
    for (int c = 0; c < nc; c++) {
        const double r0 = rx[c], r1 = ry[c], r2 = rz[c], v0 = ux[c], v1 = uy[c], v2 = uz[c];
        const double r = sqrt(r0 * r0 + r1 * r1 + r2 * r2);
        const double xi = 1.0 - r;
        const int on = xi > 0.0;
        const double inv_r = 1.0 / r;
        const double n0 = r0 * inv_r, n1 = r1 * inv_r, n2 = r2 * inv_r;
        const double vn = v0 * n0 + v1 * n1 + v2 * n2;
        double f_n = sqrt(HYB_R_EFF * xi) * (k_n * xi - g_n * HYB_M_EFF * vn);
        f_n = f_n < 0.0 ? 0.0 : f_n;
        const double a = HYB_R - 0.5 * xi;
        const double s0 = a * (ix[c] + jx[c]), s1 = a * (iy[c] + jy[c]), s2 = a * (iz[c] + jz[c]);
        const double c0 = n1 * s2 - n2 * s1, c1 = n2 * s0 - n0 * s2, c2 = n0 * s1 - n1 * s0;
        const double vt0 = v0 - n0 * vn + c0, vt1 = v1 - n1 * vn + c1, vt2 = v2 - n2 * vn + c2;
        const double d0 = ix[c] - jx[c], d1 = iy[c] - jy[c], d2 = iz[c] - jz[c];
        const double vr0 = (d1 * n2 - d2 * n1) * R_r, vr1 = (d2 * n0 - d0 * n2) * R_r,
                     vr2 = (d0 * n1 - d1 * n0) * R_r;
        const double ws = n0 * d0 + n1 * d1 + n2 * d2;
        const double x0 = q0[c], x1 = q1[c], x2 = q2[c], x3 = q3[c], x4 = q4[c], x5 = q5[c],
                     x6 = q6[c];
        double ft0, ft1, ft2, fr0, fr1, fr2, ts, g0, g1, g2, g3, g4, g5, g6;
        slider3_select(k_t, g_t, mu_t * f_n, x0, x1, x2, vt0, vt1, vt2, &ft0, &ft1, &ft2, &g0,
                       &g1, &g2);
        slider3_select(k_r, g_r, mu_r * f_n, x3, x4, x5, vr0, vr1, vr2, &fr0, &fr1, &fr2, &g3,
                       &g4, &g5);
        slider1_select(k_s, g_s, mu_s * f_n * l_s, x6, ws, &ts, &g6);
        /* keep the springs in the rotating tangent plane: d(xi.n)/dt = 0 */
        const double ct = (x0 * v0 + x1 * v1 + x2 * v2) * inv_r;
        const double cr = (x3 * v0 + x4 * v1 + x5 * v2) * inv_r;
        e0[c] = on ? g0 - ct * n0 : 0.0;
        e1[c] = on ? g1 - ct * n1 : 0.0;
        e2[c] = on ? g2 - ct * n2 : 0.0;
        e3[c] = on ? g3 - cr * n0 : 0.0;
        e4[c] = on ? g4 - cr * n1 : 0.0;
        e5[c] = on ? g5 - cr * n2 : 0.0;
        e6[c] = on ? g6 : 0.0;
        m0[c] = on ? vt0 : 0.0;
        m1[c] = on ? vt1 : 0.0;
        m2[c] = on ? vt2 : 0.0;
        m3[c] = on ? vr0 : 0.0;
        m4[c] = on ? vr1 : 0.0;
        m5[c] = on ? vr2 : 0.0;
        m6[c] = on ? ws : 0.0;
        fn[c] = on ? f_n : 0.0;
        /* forces and torques (section 3, "Application") */
        const double xt0 = n1 * ft2 - n2 * ft1, xt1 = n2 * ft0 - n0 * ft2, xt2 = n0 * ft1 - n1 * ft0;
        const double xr0 = n1 * fr2 - n2 * fr1, xr1 = n2 * fr0 - n0 * fr2, xr2 = n0 * fr1 - n1 * fr0;
        const double cm0 = -a * xt0, cm1 = -a * xt1, cm2 = -a * xt2;
        const double ro0 = R_r * xr0, ro1 = R_r * xr1, ro2 = R_r * xr2;
        const double tw0 = ts * n0, tw1 = ts * n1, tw2 = ts * n2;
        Fx[c] = on ? f_n * n0 + ft0 : 0.0;
        Fy[c] = on ? f_n * n1 + ft1 : 0.0;
        Fz[c] = on ? f_n * n2 + ft2 : 0.0;
        Tix[c] = on ? cm0 + ro0 + tw0 : 0.0;
        Tiy[c] = on ? cm1 + ro1 + tw1 : 0.0;
        Tiz[c] = on ? cm2 + ro2 + tw2 : 0.0;
        Tjx[c] = on ? cm0 - ro0 - tw0 : 0.0;
        Tjy[c] = on ? cm1 - ro1 - tw1 : 0.0;
        Tjz[c] = on ? cm2 - ro2 - tw2 : 0.0;
        XI[c] = xi;
    }
}

/* Contacts per chunk: the chunk's blocks (N_BLOCKS x HYB_CHUNK doubles, 11 kB) stay in the
 * L1 cache between the gather, the kernel and the sums, and live on the stack, so that the
 * gather addresses them from one base register.  One pass over all pairs with blocks of
 * 8 n + 16 doubles ran 1.8x slower where that stride was a multiple of 4 KiB (n = 254): its
 * 19 streams fell into the same L1 sets (README "Cost of a whole population"). */
enum { HYB_CHUNK = 32 };

void hyb_contacts_eval(const hyb_params *p, int nc, const int *ci, const int *cj, int n,
                       const double *u, const double *sp, double *dsp, double *vmid,
                       double *fnmid, double *F, double *T, double *max_overlap) {
    const double *x = u, *y = u + n, *z = u + 2 * n, *vx = u + 3 * n, *vy = u + 4 * n,
                 *vz = u + 5 * n, *wx = u + 6 * n, *wy = u + 7 * n, *wz = u + 8 * n;
    double b[N_BLOCKS][HYB_CHUNK] __attribute__((aligned(64)));
    if (p->classic_sds) memset(dsp, 0, HYB_SPRING_LEN * (size_t)nc * sizeof(double));
    for (int c0 = 0; c0 < nc; c0 += HYB_CHUNK) {
        const int m = nc - c0 < HYB_CHUNK ? nc - c0 : HYB_CHUNK;
        const int *ic = ci + c0, *jc = cj + c0;
        const double *s = sp + (size_t)c0 * HYB_SPRING_LEN;
        for (int k = 0; k < m; k++) { /* gather the pairs into contiguous blocks */
            const int i = ic[k], j = jc[k];
            b[R0][k] = x[i] - x[j];
            b[R1][k] = y[i] - y[j];
            b[R2][k] = z[i] - z[j];
            b[V0][k] = vx[i] - vx[j];
            b[V1][k] = vy[i] - vy[j];
            b[V2][k] = vz[i] - vz[j];
            b[WI0][k] = wx[i];
            b[WI1][k] = wy[i];
            b[WI2][k] = wz[i];
            b[WJ0][k] = wx[j];
            b[WJ1][k] = wy[j];
            b[WJ2][k] = wz[j];
            for (int q = 0; q < HYB_SPRING_LEN; q++) b[S0 + q][k] = s[k * HYB_SPRING_LEN + q];
        }
        contacts_kernel(p, m, &b[0][0], HYB_CHUNK);
        if (!p->classic_sds) { /* back to the per-contact layout of the springs */
            double *d = dsp + (size_t)c0 * HYB_SPRING_LEN;
            for (int k = 0; k < m; k++)
                for (int q = 0; q < HYB_SPRING_LEN; q++) d[k * HYB_SPRING_LEN + q] = b[E0 + q][k];
        } else { /* classic SDS: springs are not ODE state; keep what the reset needs */
            for (int k = 0; k < m; k++) {
                for (int q = 0; q < HYB_SPRING_LEN; q++)
                    vmid[(size_t)(c0 + k) * HYB_SPRING_LEN + q] = b[VM0 + q][k];
                fnmid[c0 + k] = b[FN][k];
            }
        }
        for (int k = 0; k < m; k++) { /* the sums, in contact order */
            const double xi = b[OUT0 + 9][k];
            if (!(xi > 0.0)) continue;
            if (xi > *max_overlap) *max_overlap = xi;
            const int i = ic[k], j = jc[k];
            for (int a = 0; a < 3; a++) {
                const double Fi = b[OUT0 + a][k];
                F[a * n + i] += Fi;
                F[a * n + j] -= Fi;
                T[a * n + i] += b[OUT0 + 3 + a][k];
                T[a * n + j] += b[OUT0 + 6 + a][k];
            }
        }
    }
}
