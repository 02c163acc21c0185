/* The two library functions GCC may emit calls to in freestanding code. */
#include <stddef.h>

void* memset(void* dest, int value, size_t n);
void* memcpy(void* dest, const void* src, size_t n);

void* memset(void* dest, int value, size_t n) {
  unsigned char* d = dest;
  while (n--) *d++ = (unsigned char)value;
  return dest;
}

void* memcpy(void* dest, const void* src, size_t n) {
  unsigned char* d = dest;
  const unsigned char* s = src;
  while (n--) *d++ = *s++;
  return dest;
}
