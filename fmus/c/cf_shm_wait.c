/* The wake-up of the isolation channel (fmus/shm_channel.py) in C: publish a sequence number
 * and wake the peer only when it sleeps; wait for one with a spin, then a futex.
 *
 * The sleep flags make the wake-up conditional, which Python cannot do safely: a waiter
 * stores "I sleep" and then reads the cell, the publisher stores the cell and then reads the
 * flag; both in sequentially consistent order (a full fence between the store and the load:
 * on x86 a store may otherwise pass a later load), so at least one sees the other's store
 * and no wake-up is lost. FUTEX_WAIT sleeps only while the cell still holds the value read.
 * A spinning peer is not woken: no system call on the fast path (each costs ~0.5-2 µs here).
 *
 * Linux only (the Python side uses it where futexes exist); compiled on first use.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/futex.h>
#include <stdint.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

static int arrived(const int32_t *cell, int32_t value, int differ)
{
    int32_t v = __atomic_load_n(cell, __ATOMIC_SEQ_CST);
    return differ ? v != value : v == value;
}

/* Store value into *cell; wake one sleeper on it if *peer_sleeps says the peer sleeps.
 * Returns 1 when the peer slept (it had to be woken), 0 otherwise. */
int cf_shm_publish(int32_t *cell, int32_t value, int32_t *peer_sleeps)
{
    __atomic_store_n(cell, value, __ATOMIC_SEQ_CST);
    if (__atomic_load_n(peer_sleeps, __ATOMIC_SEQ_CST)) {
        syscall(SYS_futex, cell, FUTEX_WAKE, 1, NULL, NULL, 0);
        return 1;
    }
    return 0;
}

/* Wait until *cell == value (differ 0) or *cell != value (differ 1): a spin of up to spin_ns
 * (0: none), then sleep on the futex, *my_sleeps set meanwhile, for up to timeout_ns.
 * Returns 0 there at once, 1 during the spin (*spun: how long it took), 2 after sleeping,
 * -1 not arrived within the timeout or a signal came (the caller's Python handles it). */
int cf_shm_wait(int32_t *cell, int32_t value, int differ, int64_t spin_ns, int64_t timeout_ns,
                int32_t *my_sleeps, int64_t *spun)
{
    int64_t start, deadline;
    unsigned i;
    if (arrived(cell, value, differ))
        return 0;
    start = now_ns();
    if (spin_ns > 0) {
        for (i = 1;; i++) {
            cpu_relax();
            if (arrived(cell, value, differ)) {
                *spun = now_ns() - start;
                return 1;
            }
            if ((i & 15) == 0 && now_ns() - start >= spin_ns)
                break;
        }
    }
    deadline = start + spin_ns + timeout_ns;
    __atomic_store_n(my_sleeps, 1, __ATOMIC_SEQ_CST);
    for (;;) {
        int32_t current = __atomic_load_n(cell, __ATOMIC_SEQ_CST);
        int64_t left;
        struct timespec ts;
        if (differ ? current != value : current == value) {
            __atomic_store_n(my_sleeps, 0, __ATOMIC_SEQ_CST);
            return 2;
        }
        left = deadline - now_ns();
        if (left <= 0) {
            __atomic_store_n(my_sleeps, 0, __ATOMIC_SEQ_CST);
            return -1;
        }
        ts.tv_sec = (time_t)(left / 1000000000LL);
        ts.tv_nsec = (long)(left % 1000000000LL);
        if (syscall(SYS_futex, cell, FUTEX_WAIT, current, &ts, NULL, 0) == -1 && errno == EINTR) {
            __atomic_store_n(my_sleeps, 0, __ATOMIC_SEQ_CST);
            return arrived(cell, value, differ) ? 2 : -1;
        }
    }
}
