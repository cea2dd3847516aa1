"""LCM through ctypes over the real liblcm.so.1: raw bytes in and out, no generated transport."""
import ctypes
import ctypes.util


class _RecvBuf(ctypes.Structure):
    # lcm_recv_buf_t of lcm.h: data, data_size, recv_utime, lcm
    _fields_ = [("data", ctypes.c_void_p), ("data_size", ctypes.c_uint32),
                ("recv_utime", ctypes.c_int64), ("lcm", ctypes.c_void_p)]


_HANDLER = ctypes.CFUNCTYPE(None, ctypes.POINTER(_RecvBuf), ctypes.c_char_p, ctypes.c_void_p)


def _load():
    for name in ("liblcm.so.1", ctypes.util.find_library("lcm")):
        if not name:
            continue
        try:
            lib = ctypes.CDLL(name)
        except OSError:
            continue
        lib.lcm_create.restype = ctypes.c_void_p
        lib.lcm_create.argtypes = [ctypes.c_char_p]
        lib.lcm_destroy.argtypes = [ctypes.c_void_p]
        lib.lcm_publish.restype = ctypes.c_int
        lib.lcm_publish.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_void_p,
                                    ctypes.c_uint]
        lib.lcm_subscribe.restype = ctypes.c_void_p
        lib.lcm_subscribe.argtypes = [ctypes.c_void_p, ctypes.c_char_p, _HANDLER, ctypes.c_void_p]
        lib.lcm_unsubscribe.restype = ctypes.c_int
        lib.lcm_unsubscribe.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        lib.lcm_handle_timeout.restype = ctypes.c_int
        lib.lcm_handle_timeout.argtypes = [ctypes.c_void_p, ctypes.c_int]
        return lib
    raise OSError("liblcm.so.1 not found (apt-get install liblcm1)")


_lib = None


def _regex_escape(channel):
    out = []
    for c in channel:
        if c in "\\^$.|?*+()[]{}":
            out.append("\\")
        out.append(c)
    return "".join(out)


class Lcm:
    """One lcm_t. url: "memq://", "udpm://239.255.76.67:7667?ttl=0", or None for LCM_DEFAULT_URL."""

    def __init__(self, url=None):
        global _lib
        if _lib is None:
            _lib = _load()
        self._lcm = _lib.lcm_create(url.encode() if url else None)
        if not self._lcm:
            raise RuntimeError("cannot start LCM on %r" % (url or "LCM_DEFAULT_URL"))
        self._subs = {}  # id(sub) -> (lcm_subscription_t*, ctypes callback kept alive)

    def publish(self, channel, data):
        """(channel, bytes) => published; raises on failure."""
        if _lib.lcm_publish(self._lcm, channel.encode(), data, len(data)) != 0:
            raise RuntimeError("lcm_publish failed on %s" % channel)

    def subscribe(self, channel, handler):
        """(exact channel, handler(channel, bytes)) => token for unsubscribe."""
        def trampoline(rbuf, chan, _user):
            buf = rbuf.contents
            handler(chan.decode(), ctypes.string_at(buf.data, buf.data_size))
        cb = _HANDLER(trampoline)
        sub = _lib.lcm_subscribe(self._lcm, _regex_escape(channel).encode(), cb, None)
        if not sub:
            raise RuntimeError("cannot subscribe to %s" % channel)
        token = len(self._subs) + 1
        while token in self._subs:
            token += 1
        self._subs[token] = (sub, cb)
        return token

    def unsubscribe(self, token):
        sub = self._subs.pop(token, None)
        if sub is not None:
            _lib.lcm_unsubscribe(self._lcm, sub[0])

    def handle_timeout(self, timeout_ms):
        """(ms) => > 0 when a message was handled, 0 on timeout, < 0 on error."""
        return _lib.lcm_handle_timeout(self._lcm, int(timeout_ms))

    def close(self):
        if self._lcm:
            for token in list(self._subs):
                self.unsubscribe(token)
            _lib.lcm_destroy(self._lcm)
            self._lcm = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
