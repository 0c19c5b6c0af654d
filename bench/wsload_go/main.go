// wsload: N headless Viser tabs from one compiled process, the Go twin of bench/wsload.py.
//
// Usage: wsload URL N SECONDS WARMUP SUBPROTOCOL FIRST_MESSAGE_HEX
//
// Each tab connects, sends the first message (the camera report that makes it a Viser client),
// then only counts the frames and bytes it receives over [WARMUP, WARMUP+SECONDS]. It prints one
// JSON line in wsload.py's shape, with how many connected. A compiled client keeps the load generator's CPU off the two
// cores being measured (bench/workers.py).
package main

import (
	"context"
	"encoding/hex"
	"encoding/json"
	"fmt"
	"os"
	"sort"
	"strconv"
	"sync"
	"time"

	"github.com/coder/websocket"
)

type counts struct {
	frames, bytes int64
	connected     bool
}

func tab(url, proto string, first []byte, start, stop time.Time, out *counts, wg *sync.WaitGroup) {
	defer wg.Done()
	ctx, cancel := context.WithDeadline(context.Background(), stop)
	defer cancel()
	conn, _, err := websocket.Dial(ctx, url, &websocket.DialOptions{Subprotocols: []string{proto}})
	if err != nil {
		return
	}
	defer conn.CloseNow()
	out.connected = true
	conn.SetReadLimit(-1)
	if conn.Write(ctx, websocket.MessageBinary, first) != nil {
		return
	}
	for {
		_, data, err := conn.Read(ctx)
		if err != nil {
			return
		}
		if time.Now().After(start) {
			out.frames++
			out.bytes += int64(len(data))
		}
	}
}

func main() {
	if len(os.Args) != 7 {
		fmt.Fprintln(os.Stderr, "usage: wsload URL N SECONDS WARMUP SUBPROTOCOL FIRST_MESSAGE_HEX")
		os.Exit(2)
	}
	url := os.Args[1]
	n, _ := strconv.Atoi(os.Args[2])
	seconds, _ := strconv.ParseFloat(os.Args[3], 64)
	warmup, _ := strconv.ParseFloat(os.Args[4], 64)
	first, err := hex.DecodeString(os.Args[6])
	if err != nil || n < 1 {
		fmt.Fprintln(os.Stderr, "wsload: bad arguments")
		os.Exit(2)
	}
	start := time.Now().Add(time.Duration(warmup * float64(time.Second)))
	stop := start.Add(time.Duration(seconds * float64(time.Second)))
	all := make([]counts, n)
	var wg sync.WaitGroup
	for i := range all {
		wg.Add(1)
		go tab(url, os.Args[5], first, start, stop, &all[i], &wg)
	}
	wg.Wait()
	connected := 0
	for _, c := range all {
		if c.connected {
			connected++
		}
	}
	fps := make([]float64, n)
	bps := make([]float64, n)
	for i, c := range all {
		fps[i] = float64(c.frames) / seconds
		bps[i] = float64(c.bytes) / seconds
	}
	sort.Float64s(fps)
	sort.Float64s(bps)
	line, _ := json.Marshal(map[string]any{
		"clients": n, "fps_median": fps[n/2], "fps_min": fps[0], "bytes_per_s_median": bps[n/2],
		"connected": connected, "errors": n - connected, "loadgen": "go",
	})
	fmt.Println(string(line))
}
