# The IPython kernel that myst-nb starts to execute the pages (docs/conf.py points IPYTHONDIR
# here). The kernel and the build talk over TCP on localhost, where ipykernel >= 7 warns at
# every start that the channel is not encrypted: for a build on one machine that is no news,
# so that one notice is filtered out (every other kernel message stays).
import logging


class _LocalTcpNotice(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return "running over TCP without encryption" not in record.getMessage()


logging.getLogger("IPKernelApp").addFilter(_LocalTcpNotice())
