# colcon environment hook of the camrl package, sourced by install/setup.sh (colcon.pkg):
# puts libtorch on LD_LIBRARY_PATH for camrl_nav, camrl_crowd_sim and camrl — the first of
# $CAMRL_LIBTORCH, $LIBTORCH and the torch package of `python3` that has lib/libtorch_cpu.so.
# The executables also carry an rpath to the libtorch they were built against; the dynamic
# loader searches LD_LIBRARY_PATH first, so an install found this way needs nothing from the
# checkout it was built in.
_camrl_libtorch=""
for _camrl_dir in "${CAMRL_LIBTORCH:-}" "${LIBTORCH:-}" \
    "$(python3 -c 'import os, torch; print(os.path.dirname(torch.__file__))' 2>/dev/null)"; do
  if [ -n "$_camrl_dir" ] && [ -e "$_camrl_dir/lib/libtorch_cpu.so" ]; then
    _camrl_libtorch="$_camrl_dir/lib"
    break
  fi
done
if [ -n "$_camrl_libtorch" ]; then
  case ":${LD_LIBRARY_PATH:-}:" in
    *":$_camrl_libtorch:"*) ;;
    *) export LD_LIBRARY_PATH="$_camrl_libtorch${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ;;
  esac
fi
unset _camrl_dir _camrl_libtorch
