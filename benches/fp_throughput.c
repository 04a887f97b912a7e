// What this CPU's floating-point units deliver: the numbers behind the kernel's bound in
// BENCHMARKS.md ("Session 12"). Build and run:
//   gcc -O2 -mavx2 -o /tmp/fp_throughput benches/fp_throughput.c && /tmp/fp_throughput
// Each line is nanoseconds per instruction: a dependent chain gives its latency, eight (or
// four) independent chains its throughput. A 256-bit add taking twice a 128-bit one means a
// 128-bit-wide datapath, where every 4-lane AVX operation costs two.
#include <immintrin.h>
#include <stdio.h>
#include <time.h>

#define N 20000000L

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

#define EIGHT(op, reg) \
    __asm__ volatile(op " %8,%0,%0\n" op " %8,%1,%1\n" op " %8,%2,%2\n" op " %8,%3,%3\n" \
                     op " %8,%4,%4\n" op " %8,%5,%5\n" op " %8,%6,%6\n" op " %8,%7,%7"   \
                     : "+x"(a), "+x"(b), "+x"(c), "+x"(d), "+x"(e), "+x"(f), "+x"(g), "+x"(h) : "x"(reg))

int main(void) {
    double t;
    {
        double x = 1.0, one = 1e-9;
        t = now_s();
        for (long i = 0; i < N; i++) __asm__ volatile("addsd %1,%0" : "+x"(x) : "x"(one));
        printf("addsd, dependent (latency): %.3f ns\n", (now_s() - t) / N * 1e9);
    }
    {
        __m128d a = _mm_set1_pd(1.0), b = a, c = a, d = a, e = a, f = a, g = a, h = a, k = _mm_set1_pd(1e-9);
        t = now_s();
        for (long i = 0; i < N; i++) EIGHT("vaddpd", k);
        printf("vaddpd xmm (2 lanes), independent: %.3f ns\n", (now_s() - t) / N / 8 * 1e9);
    }
    {
        __m256d a = _mm256_set1_pd(1.0), b = a, c = a, d = a, e = a, f = a, g = a, h = a, k = _mm256_set1_pd(1e-9);
        t = now_s();
        for (long i = 0; i < N; i++) EIGHT("vaddpd", k);
        printf("vaddpd ymm (4 lanes), independent: %.3f ns\n", (now_s() - t) / N / 8 * 1e9);
    }
    {
        __m256d a = _mm256_set1_pd(1.0), b = a, c = a, d = a, e = a, f = a, g = a, h = a, k = _mm256_set1_pd(1.0);
        t = now_s();
        for (long i = 0; i < N; i++) EIGHT("vmulpd", k);
        printf("vmulpd ymm, independent: %.3f ns\n", (now_s() - t) / N / 8 * 1e9);
    }
    {
        __m256d x = _mm256_set1_pd(2.0), y = _mm256_set1_pd(3.0), r0, r1, r2, r3;
        t = now_s();
        for (long i = 0; i < N / 4; i++)
            __asm__ volatile("vdivpd %4,%5,%0\nvdivpd %4,%5,%1\nvdivpd %4,%5,%2\nvdivpd %4,%5,%3"
                             : "=x"(r0), "=x"(r1), "=x"(r2), "=x"(r3) : "x"(x), "x"(y));
        printf("vdivpd ymm, independent: %.3f ns\n", (now_s() - t) / N * 1e9);
    }
    {
        __m256d x = _mm256_set1_pd(2.0), r0, r1, r2, r3;
        t = now_s();
        for (long i = 0; i < N / 4; i++)
            __asm__ volatile("vsqrtpd %4,%0\nvsqrtpd %4,%1\nvsqrtpd %4,%2\nvsqrtpd %4,%3"
                             : "=x"(r0), "=x"(r1), "=x"(r2), "=x"(r3) : "x"(x));
        printf("vsqrtpd ymm, independent: %.3f ns\n", (now_s() - t) / N * 1e9);
    }
    {
        __m256d x = _mm256_set1_pd(2.0), s = _mm256_set1_pd(1.0000001);
        t = now_s();
        for (long i = 0; i < N / 4; i++) __asm__ volatile("vdivpd %1,%0,%0" : "+x"(x) : "x"(s));
        printf("vdivpd ymm, dependent (latency): %.3f ns\n", (now_s() - t) / (N / 4) * 1e9);
    }
    return 0;
}
