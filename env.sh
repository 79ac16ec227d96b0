# Environment of crawler_ros: the venv, the colcon install, DDS kept on this machine.
# POSIX sh; source it from the repo root: `. ./env.sh` (bash and zsh also from anywhere).

_crawler_env=''
if [ -n "${BASH_SOURCE:-}" ]; then
    _crawler_env=$BASH_SOURCE
elif [ -n "${ZSH_VERSION:-}" ]; then
    eval '_crawler_env=${(%):-%x}'
elif [ -f ./env.sh ]; then
    # plain sh cannot tell which file it is sourcing: the repo root is the working directory
    _crawler_env=./env.sh
fi
_crawler_repo=$(cd "$(dirname "${_crawler_env:-.}")" 2>/dev/null && pwd -P)

if [ -z "$_crawler_env" ] || [ ! -f "$_crawler_repo/package.xml" ]; then
    echo 'env.sh: source it from the crawler_ros repo root: . ./env.sh' >&2
    unset _crawler_env _crawler_repo
    return 1
elif [ ! -x "$_crawler_repo/.venv/bin/python" ]; then
    echo "env.sh: no venv in $_crawler_repo: run make setup" >&2
    unset _crawler_env _crawler_repo
    return 1
fi

# _crawler_prepend VAR DIR: put DIR first in the path list VAR, once.
_crawler_prepend() {
    eval "_crawler_value=\${$1:-}"
    case ":$_crawler_value:" in
        *":$2:"*) ;;
        *) eval "export $1=\"\$2\${_crawler_value:+:\$_crawler_value}\"" ;;
    esac
    unset _crawler_value
}

. "$_crawler_repo/.venv/bin/activate"

# The ROS 2 wheels are an ament prefix of their own (rclpy finds the rmw and the message
# packages through it); colcon's setup.sh then puts the package's prefix before it.
_crawler_prepend AMENT_PREFIX_PATH "$_crawler_repo/.venv"
if [ -f "$_crawler_repo/install/setup.sh" ]; then
    . "$_crawler_repo/install/setup.sh"
fi
# What setup.sh should have set, in case it did not (or the package is not built yet).
_crawler_prefix="$_crawler_repo/install/crawler_ros"
_crawler_site=$("$_crawler_repo/.venv/bin/python" -c \
    'import sys; print("lib/python%d.%d/site-packages" % sys.version_info[:2])')
_crawler_prepend AMENT_PREFIX_PATH "$_crawler_prefix"
_crawler_prepend PYTHONPATH "$_crawler_prefix/$_crawler_site"
_crawler_prepend PATH "$_crawler_prefix/bin"

# DDS discovery stays on loopback, on a domain of this shell's own unless one is chosen.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# The Fast DDS profile (announcements every 0.5 s: a late participant is discovered at once;
# docs/reliability.md, Discovery). Fast DDS 2.14 reads the FASTRTPS_ name, 3.x the FASTDDS_ one.
export FASTRTPS_DEFAULT_PROFILES_FILE="$_crawler_repo/config/fastdds.xml"
export FASTDDS_DEFAULT_PROFILES_FILE="$_crawler_repo/config/fastdds.xml"
# 1..49: test runs claim 50..101 (crawler_ros/harness.py, docs/testing.md "Domains").
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
    ROS_DOMAIN_ID=$(( ($(id -u) + $$) % 49 + 1 ))
    export ROS_DOMAIN_ID
fi

unset _crawler_env _crawler_repo _crawler_prefix _crawler_site
unset -f _crawler_prepend
