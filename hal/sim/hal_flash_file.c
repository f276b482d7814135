/* File-backed configuration flash; see hal_flash_file.h. */
#include "hal_flash_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static uint8_t s_img[HAL_FLASH_FILE_BYTES];
static char s_path[4096];
static int s_fd = -1;
static int s_open;
static int s_write_failed;
static int s_ready; /* s_img holds the flash: a file's image, or erased memory */

/* Without a file the flash is memory, erased at first use: a board whose
 * configuration lasts as long as the process. */
static void s_prepare(void)
{
    if (!s_ready) {
        memset(s_img, 0xFF, sizeof s_img);
        s_ready = 1;
    }
}

int hal_flash_file_open(const char *path, char *err, size_t errlen)
{
    (void)hal_flash_file_close();
    memset(s_img, 0xFF, sizeof s_img);
    s_ready = 1;
    if (strlen(path) >= sizeof s_path) {
        snprintf(err, errlen, "--flash %s: path too long", path);
        return -1;
    }
    snprintf(s_path, sizeof s_path, "%s", path);
    s_write_failed = 0;
    const int fd = open(path, O_RDONLY);
    if (fd < 0) {
        if (errno != ENOENT) {
            snprintf(err, errlen, "--flash %s: cannot read: %s", path, strerror(errno));
            return -1;
        }
        s_open = 1; /* no file yet: an erased flash */
        return 0;
    }
    struct stat sb;
    if (fstat(fd, &sb) != 0 ||
        (sb.st_size != 0 && sb.st_size != (off_t)HAL_FLASH_FILE_BYTES)) {
        snprintf(err, errlen, "--flash %s: not a flash image (%lld bytes; expected 0 or %u)",
                 path, (long long)sb.st_size, HAL_FLASH_FILE_BYTES);
        (void)close(fd);
        return -1;
    }
    if (sb.st_size != 0 && read(fd, s_img, sizeof s_img) != (ssize_t)sizeof s_img) {
        snprintf(err, errlen, "--flash %s: short read", path);
        (void)close(fd);
        return -1;
    }
    (void)close(fd);
    s_open = 1;
    return 0;
}

int hal_flash_file_close(void)
{
    int rc = s_write_failed ? -1 : 0;
    if (s_fd >= 0) {
        if (fsync(s_fd) != 0 || close(s_fd) != 0) {
            rc = -1;
        }
        s_fd = -1;
    }
    s_open = 0;
    s_ready = 0;
    return rc;
}

/* Byte offset in the image of (page, offset), or -1 if not served. */
static long s_where(uint32_t page, uint32_t offset, uint32_t len)
{
    s_prepare();
    if (page < HAL_FLASH_CFG_PAGE0 || page > HAL_FLASH_CFG_PAGE1 ||
        offset > HAL_FLASH_PAGE_SIZE || len > HAL_FLASH_PAGE_SIZE - offset) {
        return -1;
    }
    return (long)(page - HAL_FLASH_CFG_PAGE0) * (long)HAL_FLASH_PAGE_SIZE + (long)offset;
}

/* Write the image's bytes [at, at+len) through to the file. The first
 * write creates it whole (erased), so it is always 4096 bytes long. */
static int s_write_through(long at, uint32_t len)
{
    if (!s_open) {
        return 0;
    }
    if (s_fd < 0) {
        s_fd = open(s_path, O_RDWR | O_CREAT, 0644);
        if (s_fd < 0) {
            s_write_failed = 1;
            return -1;
        }
        struct stat sb;
        if (fstat(s_fd, &sb) != 0) {
            s_write_failed = 1;
            return -1;
        }
        if (sb.st_size != (off_t)HAL_FLASH_FILE_BYTES) {
            uint8_t erased[HAL_FLASH_FILE_BYTES];
            memset(erased, 0xFF, sizeof erased);
            if (pwrite(s_fd, erased, sizeof erased, 0) != (ssize_t)sizeof erased) {
                s_write_failed = 1;
                return -1;
            }
        }
    }
    if (pwrite(s_fd, &s_img[at], len, (off_t)at) != (ssize_t)len) {
        s_write_failed = 1;
        return -1;
    }
    return 0;
}

int hal_flash_erase_page(uint32_t page)
{
    const long at = s_where(page, 0U, HAL_FLASH_PAGE_SIZE);
    if (at < 0) {
        return -1;
    }
    memset(&s_img[at], 0xFF, HAL_FLASH_PAGE_SIZE);
    return s_write_through(at, HAL_FLASH_PAGE_SIZE);
}

int hal_flash_program64(uint32_t page, uint32_t offset, uint64_t dword)
{
    const long at = s_where(page, offset, 8U);
    if (at < 0 || offset % 8U != 0U) {
        return -1;
    }
    uint64_t cur;
    memcpy(&cur, &s_img[at], 8U);
    if (cur != UINT64_MAX) {
        return -2; /* not erased: the chip refuses (RM0440 PROGERR) */
    }
    /* Little-endian as on the Cortex-M4, whatever the host. */
    for (unsigned i = 0U; i < 8U; ++i) {
        s_img[at + (long)i] = (uint8_t)(dword >> (8U * i));
    }
    return s_write_through(at, 8U);
}

int hal_flash_read(uint32_t page, uint32_t offset, void *dst, uint32_t len)
{
    const long at = s_where(page, offset, len);
    if (at < 0) {
        return -1;
    }
    memcpy(dst, &s_img[at], len);
    return 0;
}
