/* The CSV text of a float64 table, the cells of crawlerfeed.floatfmt byte for byte, in C.
 *
 * A finite value x with 1e-280 < |x| < 1e280 is written "%+.16e": D = round(|x|·10^(16−e))
 * with 10^16 <= D < 10^17 from the double-double product of |x| and 10^(16−e) = hi + lo
 * (Dekker's two-product, the tables given by the caller), as crawlerfeed.floatfmt computes
 * it in numpy: the same operations in the same order (no fused multiply-add, -ffp-contract=off),
 * so the same digits. 0 is "+0.0000000000000000e+00" (−0 with its sign), nan and ±inf as
 * Python writes them. The exponent has two digits, three for every cell of a chunk of rows
 * that needs three (as floatfmt's chunks). A chunk holding a value beyond 1e±280 (other
 * than 0) is refused (return −1): the caller formats it with floatfmt.
 *
 * cf_csv_chunk(cols, ncols, row0, nrows, tables, out) writes rows row0 … row0+nrows−1 of the
 * columns cols[0..ncols−1] into out (room for nrows·ncols·25 bytes) and returns the bytes
 * written, each row ended by '\n'. cf_csv_rows(rows, ncols, nrows, tables, out) does the same
 * for a row-major block (row r, column j at rows[r·ncols + j]), as a run hands its rows over.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#define SPLIT 134217729.0   /* 2^27 + 1 */
#define LIMIT 1e280
#define ROUND 6755399441055744.0   /* 1.5 · 2^52 */
#define LOG10_2 0.30102999566398119521

static const char PAIRS[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

static int64_t mantissa(double a, int e, const double *hi_t, const double *lo_t, const double *hh_t,
                        const double *hl_t)
{
    int idx = 16 - e + 300;
    double hi = hi_t[idx], lo = lo_t[idx], bh = hh_t[idx], bl = hl_t[idx];
    double p = a * hi;
    double c = SPLIT * a;
    double ah = c - (c - a);
    double al = a - ah;
    double err = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
    double y = err + a * lo;                  /* |y| < 2^51: */
    double r = (y + ROUND) - ROUND;           /* rint(y) (ties to even), without a libm call */
    return (int64_t)p + (int64_t)r;
}

/* (D, e) of 1e-280 < a < 1e280, as floatfmt._digits */
static int64_t digits(double a, int *e_out, const double *const tables[4])
{
    /* floor(log10 a) within one, from the binary exponent b - 1 of a (a = m·2^(b-1),
       1 <= m < 2; 78913 / 2^18 ≈ log10 2); the loop below corrects it, as it corrects
       floatfmt's log10 near powers of ten */
    uint64_t bits;
    memcpy(&bits, &a, sizeof bits);
    int b2 = (int)((bits >> 52) & 0x7FF) - 1023;
    int e = (b2 * 78913) >> 18;
    int64_t d = mantissa(a, e, tables[0], tables[1], tables[2], tables[3]);
    for (int k = 0; k < 2; k++) {
        if (d < 100000000000000000LL && d >= 10000000000000000LL)
            break;
        e += d >= 100000000000000000LL ? 1 : -1;
        d = mantissa(a, e, tables[0], tables[1], tables[2], tables[3]);
    }
    *e_out = e;
    return d;
}

static char QUADS[40000];   /* "0000" … "9999" */

static void init_quads(void)
{
    for (int i = 0; i < 10000; i++) {
        QUADS[4 * i] = (char)('0' + i / 1000);
        QUADS[4 * i + 1] = (char)('0' + i / 100 % 10);
        QUADS[4 * i + 2] = (char)('0' + i / 10 % 10);
        QUADS[4 * i + 3] = (char)('0' + i % 10);
    }
}

static char *put_cell(char *o, double x, int64_t d, int e, int wide)
{
    *o++ = signbit(x) ? '-' : '+';
    uint64_t top = (uint64_t)d / 100000000u;          /* lead digit and 8 digits */
    uint32_t lo = (uint32_t)((uint64_t)d - top * 100000000u);
    uint32_t lead = (uint32_t)(top / 100000000u), hi = (uint32_t)(top - (uint64_t)lead * 100000000u);
    o[0] = (char)('0' + lead);
    o[1] = '.';
    memcpy(o + 2, QUADS + 4 * (hi / 10000), 4);
    memcpy(o + 6, QUADS + 4 * (hi % 10000), 4);
    memcpy(o + 10, QUADS + 4 * (lo / 10000), 4);
    memcpy(o + 14, QUADS + 4 * (lo % 10000), 4);
    o[18] = 'e';
    o[19] = e < 0 ? '-' : '+';
    o += 20;
    int ea = e < 0 ? -e : e;
    if (wide)
        *o++ = (char)('0' + ea / 100);
    memcpy(o, PAIRS + 2 * (ea % 100), 2);
    return o + 2;
}

/* the chunk with `wide` exponents; -1: a value beyond 1e±280, -2: an exponent needs 3 digits */
static long chunk(const double *const *cols, const double *rows, int ncols, long row0, long nrows,
                  const double *const tables[4], int wide, char *out)
{
    char *o = out;
    for (long r = row0; r < row0 + nrows; r++) {
        for (int j = 0; j < ncols; j++) {
            double x = rows ? rows[r * ncols + j] : cols[j][r], a = fabs(x);
            if (a > 1e-280 && a < LIMIT) {
                int e;
                int64_t d = digits(a, &e, tables);
                if (!wide && (e >= 100 || e <= -100))
                    return -2;
                o = put_cell(o, x, d, e, wide);
            } else if (a == 0.0) {
                o = put_cell(o, x, 0, 0, wide);
            } else if (isnan(x)) {
                memcpy(o, "nan", 3);
                o += 3;
            } else if (isinf(x)) {
                if (x < 0)
                    *o++ = '-';
                memcpy(o, "inf", 3);
                o += 3;
            } else {
                return -1;   /* an extreme: Python's repr, in floatfmt */
            }
            *o++ = ',';
        }
        o[-1] = '\n';
    }
    return (long)(o - out);
}

long cf_csv_chunk(const double *const *cols, int ncols, long row0, long nrows, const double *const tables[4],
                  char *out)
{
    if (QUADS[0] != '0')
        init_quads();
    long n = chunk(cols, NULL, ncols, row0, nrows, tables, 0, out);
    return n == -2 ? chunk(cols, NULL, ncols, row0, nrows, tables, 1, out) : n;
}

long cf_csv_rows(const double *rows, int ncols, long nrows, const double *const tables[4], char *out)
{
    if (QUADS[0] != '0')
        init_quads();
    long n = chunk(NULL, rows, ncols, 0, nrows, tables, 0, out);
    return n == -2 ? chunk(NULL, rows, ncols, 0, nrows, tables, 1, out) : n;
}
