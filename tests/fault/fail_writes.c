/* A full disk without root, for the CLI full-disk tests: preloaded
 * (LD_PRELOAD), it makes write(2) and pwrite(2) on files under the folder
 * SHEARLAB_FAIL_WRITES_UNDER fail with ENOSPC once SHEARLAB_FAIL_WRITES_AFTER
 * bytes (default 0) have gone there. Only calls through the dynamic linker
 * are caught: shearlab's own writer and HDF5's, not glibc's stdio. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

static unsigned long long written;

static int fails(int fd, size_t count) {
  const char* under = getenv("SHEARLAB_FAIL_WRITES_UNDER");
  if (!under || !*under) return 0;
  char link[64], target[4096];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t n = readlink(link, target, sizeof target - 1);
  if (n <= 0) return 0;
  target[n] = '\0';
  if (strncmp(target, under, strlen(under)) != 0) return 0;
  const char* after = getenv("SHEARLAB_FAIL_WRITES_AFTER");
  const unsigned long long limit = after ? strtoull(after, NULL, 10) : 0;
  if (__atomic_add_fetch(&written, count, __ATOMIC_SEQ_CST) <= limit) return 0;
  errno = ENOSPC;
  return 1;
}

ssize_t write(int fd, const void* buf, size_t count) {
  static ssize_t (*real)(int, const void*, size_t);
  if (!real) real = (ssize_t(*)(int, const void*, size_t))dlsym(RTLD_NEXT, "write");
  return fails(fd, count) ? -1 : real(fd, buf, count);
}

ssize_t pwrite(int fd, const void* buf, size_t count, off_t offset) {
  static ssize_t (*real)(int, const void*, size_t, off_t);
  if (!real) real = (ssize_t(*)(int, const void*, size_t, off_t))dlsym(RTLD_NEXT, "pwrite");
  return fails(fd, count) ? -1 : real(fd, buf, count, offset);
}

ssize_t pwrite64(int fd, const void* buf, size_t count, off64_t offset) {
  static ssize_t (*real)(int, const void*, size_t, off64_t);
  if (!real) real = (ssize_t(*)(int, const void*, size_t, off64_t))dlsym(RTLD_NEXT, "pwrite64");
  return fails(fd, count) ? -1 : real(fd, buf, count, offset);
}
