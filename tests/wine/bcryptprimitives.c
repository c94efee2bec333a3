/* Test-only stand-in for Windows' bcryptprimitives.dll under Wine.
 *
 * Rust's standard library on Windows 10 and later takes its random bytes
 * from ProcessPrng in bcryptprimitives.dll. Debian's Wine 8.0 has no such
 * DLL, so no Rust program (the harness tests, and the FMU's own DLL) can be
 * loaded under it. This DLL, placed beside the test executables and never
 * shipped in an FMU, provides ProcessPrng on top of advapi32's
 * RtlGenRandom (SystemFunction036), which Wine implements. On real
 * Windows the system's own bcryptprimitives.dll is used instead. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    while (length > 0) {
        ULONG n = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (!SystemFunction036(data, n))
            return FALSE;
        data += n;
        length -= n;
    }
    return TRUE;
}
