/* Pulls N depth frames through the libfreenect sync API and writes each as
 * "<device timestamp>\n" + 640*480 uint16 to OUT. Run it against Debian's
 * fakenect library (LD_LIBRARY_PATH=.../fakenect FAKENECT_PATH=REC) to replay a
 * recording through the real libfreenect API. */
#include <libfreenect_sync.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: fakenect_dump N OUT\n");
    return 2;
  }
  const int n = atoi(argv[1]);
  FILE* out = fopen(argv[2], "wb");
  if (!out) return 1;
  for (int i = 0; i < n; ++i) {
    void* data = NULL;
    uint32_t ts = 0;
    if (freenect_sync_get_depth(&data, &ts, 0, FREENECT_DEPTH_11BIT) != 0) {
      fprintf(stderr, "freenect_sync_get_depth failed\n");
      return 1;
    }
    fprintf(out, "%u\n", ts);
    fwrite(data, 2, 640 * 480, out);
  }
  fclose(out);
  freenect_sync_stop();
  return 0;
}
